"""``SnakeGym/PoleTaper-v0``: climb a pole whose diameter changes gradually."""

from __future__ import annotations

from snake_gym.envs.pole_transition import (
    MAX_CHANGE_HEIGHT_M,
    POLE_ABOVE_CHANGE_M,
    _check_diameters,
    _DiameterChangeEnv,
)
from snake_gym.envs.arguments import real_arg
from snake_gym.setups import TAPER_LENGTH_M, TRANSITION_STEP_M
from snake_gym.pole import PoleProfile


class PoleTaperEnv(_DiameterChangeEnv):
    """Climb a pole whose diameter changes linearly from ``diameters[0]`` to ``diameters[1]`` over
    ``taper_length`` metres, starting at ``transition_height``.

    ## Description

    The gradual counterpart of :class:`~snake_gym.envs.pole_transition.PoleTransitionEnv` (same start, same
    single ``nu``): a 10 cm -> 5 cm taper over 0.5 m by default.  Actions, observations, reward terms and
    episode end are those of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.

    ## Success

    ``info["is_success"]``: the centre of mass is ``success_margin`` (m) above the top of the taper, and the
    robot has not fallen.

    ## Arguments

    | name | type | default | meaning |
    |---|---|---|---|
    | ``diameters`` | (float, float) | (0.10, 0.05) | diameter below and above the taper (m) |
    | ``transition_height`` | float | 1.15 | height where the taper begins (m, at most 1000) |
    | ``taper_length`` | float | 0.5 | height over which the diameter changes (m, at most 1000) |
    | ``nu`` | float or None | None | spatial frequency (rad/joint) the robot is placed with and keeps; None: :func:`~snake_gym.envs.pole_transition.common_nu` of the diameters |
    | ``episode_duration`` | float | 40.0 | time limit (s) |
    | ``success_margin`` | float | 0.0 | how far past the taper the centre of mass must be (m) |

    and every argument of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.

    ## Version History

    * v0: initial release.
    """

    def __init__(self, diameters=(0.10, 0.05), transition_height: float = TRANSITION_STEP_M, *,
                 taper_length: float = TAPER_LENGTH_M, nu: float | None = None, episode_duration: float = 40.0,
                 success_margin: float = 0.0, **kwargs):
        self.diameters, self.transition_height, self.success_margin = _check_diameters(
            diameters, transition_height, success_margin)
        self.taper_length = real_arg("taper_length", taper_length, lambda v: 0 < v <= MAX_CHANGE_HEIGHT_M,
                                     f"a length in (0, {MAX_CHANGE_HEIGHT_M:g}] m")
        top = self.transition_height + self.taper_length
        pole = PoleProfile.taper(*self.diameters, self.transition_height, top, height_m=top + POLE_ABOVE_CHANGE_M)
        self._build(pole, top, nu, episode_duration, kwargs)
