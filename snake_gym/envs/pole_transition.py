"""``SnakeGym/PoleTransition-v1``: climb over a step change of pole diameter, narrowing or widening."""

from __future__ import annotations

import numpy as np

from snake_gym.envs.arguments import config_arg, real_arg, robot_kwarg
from snake_gym.envs.context import POLE_ABOVE_CHANGE_M, WINDOW_FRACTION, EpisodeContext, FixedContext
from snake_gym.envs.pole_climb import no_contexts, placement_args, renamed_error
from snake_gym.envs.snake_pole_env import SnakePoleEnv
from snake_gym.hold import HoldConfig
from snake_gym.pole import PoleProfile
from snake_gym.robot import SnakeRobotConfig
from snake_gym.setups import TRANSITION_NU, TRANSITION_START_HEIGHT_M, TRANSITION_STEP_M
from snake_gym.sim import wrap_for_pole

#: The highest change of diameter, and the longest taper, taken (m): a kilometre is past any robot's climb, and
#: far below where adding the pole above the change would be lost to float rounding.
MAX_CHANGE_HEIGHT_M = 1000.0
# WINDOW_FRACTION (where in the window of nu common_nu chooses) and POLE_ABOVE_CHANGE_M (the pole above the
# change) are snake_gym.envs.context's, one definition for the tasks and the family.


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


def change_env_context(diameters, pole: PoleProfile, nu, episode_duration, start_height, hold, kwargs
                       ) -> EpisodeContext:
    """The context of a step or taper task from its arguments: ``nu`` checked to wrap both diameters."""
    robot_kwarg(kwargs)  # a dict from a config becomes the robot it describes
    robot = kwargs.get("robot") or SnakeRobotConfig()
    duration = real_arg("episode_duration", episode_duration, lambda v: v > 0, "a positive time (s)")
    start_height, nu = placement_args(start_height, nu)
    if nu is None:
        nu = common_nu(diameters, robot)
    for diameter in diameters:  # both diameters must be wrapped at the one nu the robot keeps
        try:
            wrap_for_pole(diameter, robot.module_length_m, robot.module_radius_m, n_joints=robot.n_joints, nu=nu)
        except ValueError as err:
            raise ValueError(f"diameters {diameters} cannot both be wrapped at nu = {nu} rad/joint (only A "
                             f"adapts, so one nu must wrap both; for 10 and 5 cm nu = 0.36-0.39): {err}") from None
    return EpisodeContext(pole, duration, hold=config_arg("hold", hold, HoldConfig), start_height_m=start_height,
                          nu=nu)


def build_change_env(env: SnakePoleEnv, context: EpisodeContext, name: str, success_margin: float, kwargs) -> None:
    """``SnakePoleEnv.__init__`` for a step or taper task, its errors naming the task's arguments."""
    try:
        SnakePoleEnv.__init__(env, FixedContext(context, name), success_margin=success_margin, **kwargs)
    except ValueError as err:
        if "above the robot's placement" in str(err):
            raise ValueError(f"transition_height must be above the robot's placement: {err}") from None
        if "cannot be placed" in str(err):
            raise ValueError(f"diameters = {context.diameters}: {err}") from None
        raise renamed_error(err, context.start_height_m) from None


class PoleTransitionEnv(SnakePoleEnv):
    """Climb a pole whose diameter steps from ``diameters[0]`` to ``diameters[1]`` at ``transition_height``.

    ## Description

    The paper's 10 cm -> 5 cm transition (experiment IV-A, Fig. 5) by default; pass ``diameters=(0.05, 0.10)``
    for a widening step (``SnakeGym/PoleWidening-v1``), which the paper climbed only with a richer gait (its
    Fig. 1).  The step is a conical shoulder 2 cm tall, as on a pipe reducer.  The robot starts 0.3 m above the
    ground, wholly below the step, wrapped at one spatial frequency ``nu`` that can wrap both diameters (the
    commanded ``nu`` stays there; only the amplitude adapts).  The named contexts ``"PoleTransition"`` and
    ``"PoleWidening"`` of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`, whose actions, observations,
    reward terms and episode end it shares; this class only turns its arguments into the context.

    ## Success

    ``info["is_success"]`` (:mod:`snake_gym.envs.success`): the centre of mass has been ``success_margin`` (m)
    above the top of the shoulder, and the robot is still on the pole at the end.

    ## Arguments

    | name | type | default | meaning |
    |---|---|---|---|
    | ``diameters`` | (float, float) | (0.10, 0.05) | diameter below and above the step (m) |
    | ``transition_height`` | float | 1.15 | height where the step begins (m, at most 1000); above the robot's placement |
    | ``nu`` | float or None | None | spatial frequency (rad/joint) the robot is placed with and keeps; None: :func:`common_nu` of the diameters (0.385 for 10 and 5 cm) |
    | ``episode_duration`` | float | 30.0 | time limit (s) |
    | ``success_margin`` | float | 0.0 | how far past the change the centre of mass must be (m) |
    | ``start_height`` | float | 0.3 | height of the robot's lowest point at placement (m) |
    | ``hold`` | :class:`~snake_gym.sim.HoldConfig`, dict or None | None | a hand (the goal then adds PoleHeld's) |

    and every argument of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv` but ``contexts``.

    ## Version History

    * v1: success is latched (once past the change, a robot still on the pole at the end succeeds, where v0
      asked for the height at the last step), and reaching the change and then falling fails; the reward adds
      the goal and fall terms; ``info`` adds ``context``, ``goal_reached`` and the hold's entries.
    * v0: initial release.
    """

    def __init__(self, diameters=(0.10, 0.05), transition_height: float = TRANSITION_STEP_M, *,
                 nu: float | None = None, episode_duration: float = 30.0, success_margin: float = 0.0,
                 start_height: float = TRANSITION_START_HEIGHT_M, hold=None, **kwargs):
        no_contexts(kwargs, "PoleTransition")
        self.diameters, self.transition_height, self.success_margin = _check_diameters(
            diameters, transition_height, success_margin)
        pole = PoleProfile.step(*self.diameters, self.transition_height,
                                height_m=self.transition_height + POLE_ABOVE_CHANGE_M)
        context = change_env_context(self.diameters, pole, nu, episode_duration, start_height, hold, kwargs)
        self.change_top = context.goal_height_m
        name = "PoleTransition" if self.diameters[0] > self.diameters[1] else "PoleWidening"
        build_change_env(self, context, name, self.success_margin, kwargs)
