"""``SnakeGym/PoleTransition-v0``: climb over a step change of pole diameter, narrowing or widening."""

from __future__ import annotations

import numpy as np

from snake_gym.envs.arguments import real_arg
from snake_gym.envs.snake_pole_env import SnakePoleEnv
from snake_gym.pole import DEFAULT_SHOULDER_M, PoleProfile
from snake_gym.robot import SnakeRobotConfig
from snake_gym.setups import TRANSITION_NU, TRANSITION_START_HEIGHT_M, TRANSITION_STEP_M
from snake_gym.sim import wrap_for_pole

#: Height of the pole above the change (m): more than any gait can climb in the default episode.
POLE_ABOVE_CHANGE_M = 3.0
#: Spatial frequency (rad/joint) the diameter-change tasks place the robot with and keep by default: the paper
#: set-up's (:data:`snake_gym.setups.TRANSITION_NU`, where the choice is explained).
DEFAULT_CHANGE_NU = TRANSITION_NU


def _check_diameters(diameters, transition_height, success_margin) -> tuple[tuple[float, float], float, float]:
    try:
        bottom, top = (float(d) for d in diameters)
    except (TypeError, ValueError):
        raise ValueError(f"diameters must be a pair (bottom, top) of diameters (m), got {diameters!r}") from None
    if not (np.isfinite(bottom) and np.isfinite(top) and bottom > 0 and top > 0 and bottom != top):
        raise ValueError(f"diameters must be two different positive diameters (m), got {diameters!r}")
    transition_height = real_arg("transition_height", transition_height, lambda v: v > 0, "a positive height (m)")
    success_margin = real_arg("success_margin", success_margin, lambda v: v >= 0, "a height >= 0 (m)")
    return (bottom, top), transition_height, success_margin


class _DiameterChangeEnv(SnakePoleEnv):
    """Shared by the step and the taper: a change of diameter above the robot, success past it."""

    def _build(self, pole: PoleProfile, change_top: float, nu: float, episode_duration: float, kwargs) -> None:
        self.change_top = change_top
        kwargs.setdefault("start_height", TRANSITION_START_HEIGHT_M)
        nu = real_arg("nu", nu, lambda v: 0 < v < np.pi / 2, "in (0, pi/2) rad/joint")
        for diameter in self.diameters:  # both diameters must be wrapped at the one nu the robot keeps
            try:
                robot = kwargs.get("robot") or SnakeRobotConfig()
                wrap_for_pole(diameter, robot.module_length_m, robot.module_radius_m, n_joints=robot.n_joints,
                              nu=nu)
            except ValueError as err:
                raise ValueError(f"diameters {self.diameters} cannot both be wrapped at nu = {nu} rad/joint (only A "
                                 f"adapts, so one nu must wrap both; for 10 and 5 cm nu = 0.36-0.39): {err}") from None
        try:
            super().__init__(pole, episode_duration=episode_duration, nu=nu, **kwargs)
        except ValueError as err:
            if "across a change" not in str(err):
                raise
            raise ValueError(f"transition_height must be above the robot's placement: {err}") from None

    def _task_step(self, truth) -> bool:
        return truth.com_height_m >= self.change_top + self.success_margin


class PoleTransitionEnv(_DiameterChangeEnv):
    """Climb a pole whose diameter steps from ``diameters[0]`` to ``diameters[1]`` at ``transition_height``.

    ## Description

    The paper's 10 cm -> 5 cm transition (experiment IV-A, Fig. 5) by default; pass ``diameters=(0.05, 0.10)``
    for a widening step, which the paper climbed only with a richer gait (its Fig. 1).  The step is a conical
    shoulder 2 cm tall, as on a pipe reducer.  The robot starts 0.3 m above the ground, wholly below the step,
    wrapped at one spatial frequency ``nu`` that can wrap both diameters (the commanded ``nu`` stays there; only
    the amplitude adapts).  Actions, observations, reward terms and episode end are those of
    :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.

    ## Success

    ``info["is_success"]``: the centre of mass is ``success_margin`` (m) above the top of the shoulder, and the
    robot has not fallen.

    ## Arguments

    | name | type | default | meaning |
    |---|---|---|---|
    | ``diameters`` | (float, float) | (0.10, 0.05) | diameter below and above the step (m) |
    | ``transition_height`` | float | 1.15 | height where the step begins (m); above the robot's placement |
    | ``nu`` | float | 0.385 | spatial frequency (rad/joint) the robot is placed with and keeps (:data:`DEFAULT_CHANGE_NU`) |
    | ``episode_duration`` | float | 30.0 | time limit (s) |
    | ``success_margin`` | float | 0.0 | how far past the change the centre of mass must be (m) |

    and every argument of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.

    ## Version History

    * v0: initial release.
    """

    def __init__(self, diameters=(0.10, 0.05), transition_height: float = TRANSITION_STEP_M, *,
                 nu: float = DEFAULT_CHANGE_NU,
                 episode_duration: float = 30.0, success_margin: float = 0.0, **kwargs):
        self.diameters, self.transition_height, self.success_margin = _check_diameters(
            diameters, transition_height, success_margin)
        pole = PoleProfile.step(*self.diameters, self.transition_height,
                                height_m=self.transition_height + POLE_ABOVE_CHANGE_M)
        self._build(pole, self.transition_height + DEFAULT_SHOULDER_M, nu, episode_duration, kwargs)
