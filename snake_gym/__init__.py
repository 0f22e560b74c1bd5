"""snake_gym: a modular snake robot climbing poles, with gait-based compliant control and learned policies.

Package map:

* :mod:`snake_gym.gait`: the gait functions (helix gait, compound serpenoid) and the package's conventions.
* :mod:`snake_gym.kinematics`: forward kinematics of the chain and the helix-for-pole map.
* :mod:`snake_gym.estimation`: the gait-parameter EKF and running it over recorded logs (no MuJoCo needed).
* :mod:`snake_gym.robot`, :mod:`snake_gym.pole`: the robot's parameters and the pole's profile, as MJCF.
* :mod:`snake_gym.sim`: :class:`~snake_gym.sim.SnakePoleSim`, the MuJoCo world the environments wrap.
* :mod:`snake_gym.controllers`: the paper's gait-space controllers.
* :mod:`snake_gym.experiments`: closed-loop rollouts and the paper's experiment set-ups.

Importing the package does not import MuJoCo.
"""

from snake_gym.gait import CompoundSerpenoid, HelixGait

__version__ = "0.1.0"

__all__ = ["CompoundSerpenoid", "HelixGait", "__version__"]
