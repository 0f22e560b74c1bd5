"""snake_gym: a modular snake robot climbing poles, with gait-based compliant control and learned policies.

Package map:

* :mod:`snake_gym.gait`: the gait functions (helix gait, compound serpenoid) and the package's conventions.
* :mod:`snake_gym.kinematics`: forward kinematics of the chain and the helix-for-pole map.
* :mod:`snake_gym.estimation`: the gait-parameter EKF and running it over recorded logs (no MuJoCo needed).
* :mod:`snake_gym.robot`, :mod:`snake_gym.pole`: the robot's parameters and the pole's (or pipe's) profile, as
  MJCF.
* :mod:`snake_gym.sim`: :class:`~snake_gym.sim.SnakePoleSim`, the MuJoCo world the environments wrap.
* :mod:`snake_gym.envs`: the Gymnasium environment (registered here: the six tasks ``SnakeGym/PoleClimb-v1``,
  ``SnakeGym/PoleTransition-v1``, ``SnakeGym/PoleTaper-v1``, ``SnakeGym/PoleHeld-v1``, and the widening
  ``SnakeGym/PoleWidening-v1`` and ``SnakeGym/PoleWideningTaper-v1``; inside a pipe ``SnakeGym/PipeClimb-v0``,
  ``SnakeGym/PipeTransition-v0`` and ``SnakeGym/PipeWidening-v0``; each a named context, and the family
  ``SnakeGym/PoleFamily-v0``, which draws a context per reset).
* :mod:`snake_gym.control_loop`: the control loop and command law the environments and experiments share.
* :mod:`snake_gym.sensor_faults`: faults of the simulated joint feedback, which the control loop handles.
* :mod:`snake_gym.controllers`: the paper's gait-space controllers, as offset laws for that loop.
* :mod:`snake_gym.experiments`: closed-loop rollouts and the paper's experiment set-ups.

Importing the package does not import MuJoCo: the environments are registered by name and built on
``gym.make``.  ``PAPER_RHO_A`` and ``PAPER_RHO_PHI`` are the project's reading of the paper's controller
offsets, in radians (0.1 and 0.05; see :mod:`snake_gym.gait`).
"""

from gymnasium.envs.registration import register

from snake_gym.gait import PAPER_RHO_A, PAPER_RHO_PHI, CompoundSerpenoid, HelixGait

__version__ = "0.1.0"

#: The tasks' ids, with their classes (module:Class): each is a named context of one environment
#: (:data:`snake_gym.envs.context.NAMED_CONTEXTS`): the six on a pole, and three inside a pipe.
TASK_IDS = {
    "SnakeGym/PoleClimb-v1": "snake_gym.envs.pole_climb:PoleClimbEnv",
    "SnakeGym/PoleTransition-v1": "snake_gym.envs.pole_transition:PoleTransitionEnv",
    "SnakeGym/PoleTaper-v1": "snake_gym.envs.pole_taper:PoleTaperEnv",
    "SnakeGym/PoleHeld-v1": "snake_gym.envs.pole_held:PoleHeldEnv",
    "SnakeGym/PoleWidening-v1": "snake_gym.envs.pole_transition:PoleTransitionEnv",
    "SnakeGym/PoleWideningTaper-v1": "snake_gym.envs.pole_taper:PoleTaperEnv",
    "SnakeGym/PipeClimb-v0": "snake_gym.envs.pipe:PipeClimbEnv",
    "SnakeGym/PipeTransition-v0": "snake_gym.envs.pipe:PipeTransitionEnv",
    "SnakeGym/PipeWidening-v0": "snake_gym.envs.pipe:PipeTransitionEnv",
}
#: The family: a context drawn per reset from the training distribution (``contexts="test_interpolation"`` or
#: ``"test_extrapolation"`` for the test splits, ``"test_pipe"`` for pipes; :mod:`snake_gym.envs.context`).
FAMILY_ID = "SnakeGym/PoleFamily-v0"
#: Every registered id, with its class.
ENV_IDS = {**TASK_IDS, FAMILY_ID: "snake_gym.envs.snake_pole_env:SnakePoleEnv"}
#: The arguments an id fixes (the others are its class's defaults): the widening ids are the step and the taper
#: of diameter mirrored, 5 cm below and 10 cm above, with the narrowing tasks' time limits (30 and 40 s); the
#: family draws from its training split.
ENV_KWARGS = {
    "SnakeGym/PoleWidening-v1": {"diameters": (0.05, 0.10)},
    "SnakeGym/PoleWideningTaper-v1": {"diameters": (0.05, 0.10)},
    "SnakeGym/PipeWidening-v0": {"diameters": (0.24, 0.30)},
    FAMILY_ID: {"contexts": "train"},
}


def task_name(env_id: str) -> str:
    """The named context of a task id (``SnakeGym/PoleClimb-v1`` -> ``PoleClimb``)."""
    return env_id.split("/")[-1].rsplit("-v", 1)[0]


def task_id(name: str) -> str:
    """The registered id of a named task (``PoleClimb`` -> ``SnakeGym/PoleClimb-v1``, ``PipeClimb`` ->
    ``SnakeGym/PipeClimb-v0``).

    Raises:
        ValueError: no task has that name (the message lists them)."""
    ids = {task_name(env_id): env_id for env_id in TASK_IDS}
    if name not in ids:
        raise ValueError(f"no task is named {name!r}; the tasks are {sorted(ids)}")
    return ids[name]


def vector_entry_name(env_id: str) -> str:
    """The name in :mod:`snake_gym.vector` of an id's vector entry point (``SnakeGym/PoleClimb-v1`` ->
    ``make_PoleClimb_v1``): a string, as Gymnasium's own ids give theirs, so that a spec serialises."""
    return "make_" + env_id.split("/")[-1].replace("-", "_")


for _env_id, _entry_point in ENV_IDS.items():
    # The time limit is the environments' own (episode_duration, in simulated seconds), so no TimeLimit.  The
    # vector entry point steps many worlds on threads (snake_gym.vector): gym.make_vec's default for these ids.
    register(id=_env_id, entry_point=_entry_point,
             vector_entry_point=f"snake_gym.vector:{vector_entry_name(_env_id)}", kwargs=ENV_KWARGS.get(_env_id, {}))

__all__ = ["CompoundSerpenoid", "ENV_IDS", "ENV_KWARGS", "FAMILY_ID", "TASK_IDS", "HelixGait", "PAPER_RHO_A", "PAPER_RHO_PHI",
           "__version__", "task_id", "task_name"]
