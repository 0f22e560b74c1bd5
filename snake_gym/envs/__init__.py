"""Gymnasium environments: the snake on a pole, observed through its gait EKF, acting by gait offsets.

* ``SnakeGym/PoleClimb-v1``: :class:`~snake_gym.envs.pole_climb.PoleClimbEnv`, climb a constant pole;
* ``SnakeGym/PoleTransition-v1``: :class:`~snake_gym.envs.pole_transition.PoleTransitionEnv`, climb over a
  step change of diameter;
* ``SnakeGym/PoleTaper-v1``: :class:`~snake_gym.envs.pole_taper.PoleTaperEnv`, climb over a taper;
* ``SnakeGym/PoleHeld-v1``: :class:`~snake_gym.envs.pole_held.PoleHeldEnv`, climb while a hand holds the
  robot for a while;
* ``SnakeGym/PoleWidening-v1`` and ``SnakeGym/PoleWideningTaper-v1``: the step's and the taper's classes with
  the diameters mirrored (5 -> 10 cm), climb over a widening (``snake_gym.ENV_KWARGS``).

The ids are registered when :mod:`snake_gym` is imported; ``gym.make("snake_gym:SnakeGym/PoleClimb-v1")``
imports it first.  The interface they share (observation, action, reward, episode end) is documented on
:class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.
"""

from snake_gym.envs.pole_climb import PoleClimbEnv
from snake_gym.envs.pole_held import PoleHeldEnv
from snake_gym.envs.pole_taper import PoleTaperEnv
from snake_gym.envs.pole_transition import PoleTransitionEnv
from snake_gym.envs.randomization import DomainRandomization
from snake_gym.envs.reward import REWARD_TERMS, RewardWeights
from snake_gym.envs.snake_pole_env import SnakePoleEnv

__all__ = ["DomainRandomization", "PoleClimbEnv", "PoleHeldEnv", "PoleTaperEnv", "PoleTransitionEnv",
           "REWARD_TERMS", "RewardWeights", "SnakePoleEnv"]
