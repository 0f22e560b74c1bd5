"""``SnakeGym/PoleTransition-v0``: climb over a step change of pole diameter, narrowing or widening."""

from __future__ import annotations

import numpy as np

from snake_gym.envs.arguments import real_arg, robot_kwarg
from snake_gym.envs.snake_pole_env import SnakePoleEnv
from snake_gym.pole import DEFAULT_SHOULDER_M, PoleProfile
from snake_gym.robot import SnakeRobotConfig
from snake_gym.setups import TRANSITION_NU, TRANSITION_START_HEIGHT_M, TRANSITION_STEP_M
from snake_gym.sim import wrap_for_pole

#: Height of the pole above the change (m): more than any gait can climb in the default episode.
POLE_ABOVE_CHANGE_M = 3.0
#: The highest change of diameter, and the longest taper, taken (m): a kilometre is past any robot's climb, and
#: far below where adding the pole above the change would be lost to float rounding.
MAX_CHANGE_HEIGHT_M = 1000.0
#: Where in the window of nu that wraps both diameters :func:`common_nu` chooses (0: the narrow pole's limit,
#: 1: the wide pole's).  The narrow pole's limit moves with the placement phase (at 10 -> 5 cm, 0.38 failed at
#: 2 of 12 phases while 0.385, 0.83 of the way up the 0.36-0.39 window, wrapped all 12), so stay near the top.
WINDOW_FRACTION = 0.8


def _wraps(diameter: float, nu: float, robot: SnakeRobotConfig) -> bool:
    try:
        wrap_for_pole(diameter, robot.module_length_m, robot.module_radius_m, n_joints=robot.n_joints, nu=nu)
    except ValueError:
        return False
    return True


def common_nu(diameters, robot: SnakeRobotConfig | None = None) -> float:
    """A spatial frequency (rad/joint) at which the robot can wrap both ``diameters`` (m), for a task whose
    gait keeps one ``nu`` while only ``A`` adapts.

    The paper set-up's :data:`~snake_gym.setups.TRANSITION_NU` if it wraps both; otherwise a point
    :data:`WINDOW_FRACTION` of the way up the window of nu that does, found by bisection between the two
    poles' own placement nu (each pole's ``helix_for_pole`` placement along ``A = 3 nu``): the narrow pole
    needs nu above the window's bottom (else A would pass the joint range), the wide pole below its top (else
    the chain would not go round).  The window is searched at placement phase 0; the environment then checks
    every start phase.

    Raises:
        ValueError: no nu wraps both (the message gives each pole's limit).
    """
    robot = robot or SnakeRobotConfig()
    narrow, wide = sorted(float(d) for d in diameters)
    if _wraps(narrow, TRANSITION_NU, robot) and _wraps(wide, TRANSITION_NU, robot):
        return TRANSITION_NU
    try:
        own = [wrap_for_pole(d, robot.module_length_m, robot.module_radius_m, n_joints=robot.n_joints).nu
               for d in (narrow, wide)]
    except ValueError as err:  # a pole the robot cannot wrap at all, whatever nu
        raise ValueError(f"diameters {(narrow, wide)}: {err}") from None
    low_end, high_end = min(own), max(own)

    def edge(diameter: float, feasible_at: float, infeasible_at: float) -> float:
        """The last feasible nu from ``feasible_at`` towards ``infeasible_at`` (to 1e-4 rad/joint)."""
        if _wraps(diameter, infeasible_at, robot):
            return infeasible_at
        good, bad = feasible_at, infeasible_at
        while abs(bad - good) > 1e-4:
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if _wraps(diameter, mid, robot) else (good, mid)
        return good

    bottom = edge(narrow, high_end, low_end)  # the narrow pole wraps at its own (larger) nu
    top = edge(wide, low_end, high_end)  # the wide pole at its own (smaller) nu
    if bottom > top:
        raise ValueError(f"no single nu wraps both {narrow} m and {wide} m poles with these modules: the "
                         f"{narrow} m pole needs nu >= {bottom:.3f} rad/joint and the {wide} m pole nu <= "
                         f"{top:.3f} (only A adapts, so one nu must wrap both); choose closer diameters")
    return bottom + WINDOW_FRACTION * (top - bottom)


def _check_diameters(diameters, transition_height, success_margin) -> tuple[tuple[float, float], float, float]:
    try:
        bottom, top = (float(d) for d in diameters)
    except (TypeError, ValueError):
        raise ValueError(f"diameters must be a pair (bottom, top) of diameters (m), got {diameters!r}") from None
    if not (np.isfinite(bottom) and np.isfinite(top) and bottom > 0 and top > 0 and bottom != top):
        raise ValueError(f"diameters must be two different positive diameters (m), got {diameters!r}")
    transition_height = real_arg("transition_height", transition_height, lambda v: 0 < v <= MAX_CHANGE_HEIGHT_M,
                                 f"a height in (0, {MAX_CHANGE_HEIGHT_M:g}] m")
    success_margin = real_arg("success_margin", success_margin, lambda v: v >= 0, "a height >= 0 (m)")
    return (bottom, top), transition_height, success_margin


class _DiameterChangeEnv(SnakePoleEnv):
    """Shared by the step and the taper: a change of diameter above the robot, success past it."""

    def _build(self, pole: PoleProfile, change_top: float, nu: float, episode_duration: float, kwargs) -> None:
        self.change_top = change_top
        kwargs.setdefault("start_height", TRANSITION_START_HEIGHT_M)
        robot_kwarg(kwargs)  # a dict from a config becomes the robot it describes
        if nu is None:
            nu = common_nu(self.diameters, kwargs.get("robot"))
        nu = real_arg("nu", nu, lambda v: 0 < v < np.pi / 2, "None or in (0, pi/2) rad/joint")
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

    def _placement_error(self, err: ValueError) -> str:
        return f"diameters = {self.diameters}: the robot cannot be placed on this pole: {err}"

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
    | ``transition_height`` | float | 1.15 | height where the step begins (m, at most 1000); above the robot's placement |
    | ``nu`` | float or None | None | spatial frequency (rad/joint) the robot is placed with and keeps; None: :func:`common_nu` of the diameters (0.385 for 10 and 5 cm) |
    | ``episode_duration`` | float | 30.0 | time limit (s) |
    | ``success_margin`` | float | 0.0 | how far past the change the centre of mass must be (m) |

    and every argument of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.

    ## Version History

    * v0: initial release.
    """

    def __init__(self, diameters=(0.10, 0.05), transition_height: float = TRANSITION_STEP_M, *,
                 nu: float | None = None,
                 episode_duration: float = 30.0, success_margin: float = 0.0, **kwargs):
        self.diameters, self.transition_height, self.success_margin = _check_diameters(
            diameters, transition_height, success_margin)
        pole = PoleProfile.step(*self.diameters, self.transition_height,
                                height_m=self.transition_height + POLE_ABOVE_CHANGE_M)
        self._build(pole, self.transition_height + DEFAULT_SHOULDER_M, nu, episode_duration, kwargs)
