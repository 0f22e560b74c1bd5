"""What success is, for every context: the goal reached, and still on the pole when the episode ends.

The goal of an :class:`~snake_gym.envs.context.EpisodeContext` is every one of these that applies to it:

* **past the changes**: on a pole whose diameter changes, the centre of mass has risen ``past_change_m``
  (default 0) above the top of the last change;
* **climbed on after the release, within the hand's limits**: with a hold, since the hand let go the centre of
  mass has climbed ``resume_climb_m`` (default 2 cm), while the hand never felt more than ``max_hold_force_n``
  (default: 140 N for a person's hand, ISO/TS 15066's quasi-static limit for the hand and fingers; 300 N for a
  vise, between what position compliance needs to be held by it and what open loop pulls, not a figure for a
  person) and the module never slipped more than ``max_grip_slip_m`` along its axis in the grip (3 cm, half a
  palm, an assumption);
* **climbed**: on a constant pole without a hold, the centre of mass has risen ``climb_m`` (default 15 cm)
  above where it settled.

Each part is latched when first met (a hand limit, once passed, fails the episode for good).  The episode
succeeds when its goal has been reached *and* the robot has not fallen by the end: ``info["is_success"]`` is
that, step by step, so its last value is the episode's; reaching the goal and then letting go is a failure.
``info["goal_reached"]`` is the latched goal alone.  The reward pays ``goal_reward`` on the step the goal is
first reached and charges ``fall_cost`` on the step the robot falls (:mod:`snake_gym.envs.reward`), so that a
return ranks policies as success does.
"""

from __future__ import annotations

from dataclasses import dataclass

from snake_gym.envs.arguments import real_arg

#: ISO/TS 15066:2016 (collaborative robots), Annex A: the largest quasi-static contact force its body model
#: allows on the hand and fingers (N), the success limit on the force a person's hand feels.
ISO_TS_15066_HAND_N = 140.0
#: The vise's success limit (N): between what position compliance needs to be held by it (about 220 N at
#: most) and what open loop pulls (480-750 N; the docs).  Not a figure for what a person can take.
VISE_MAX_HOLD_FORCE_N = 300.0


@dataclass(frozen=True)
class SuccessCriteria:
    """The thresholds of the goal (the module docstring says which apply to a context).

    Attributes:
        climb_m: climb (m) that counts on a constant pole without a hold.
        past_change_m: how far past the last change the centre of mass must be (m).
        resume_climb_m: climb after the release (m) a held episode needs.
        max_hold_force_n: largest force the hand may feel (N); None: 140 for a person's hand, 300 for a vise.
        max_grip_slip_m: largest slip of the module along its axis in a person's grip (m).
    """

    climb_m: float = 0.15
    past_change_m: float = 0.0
    resume_climb_m: float = 0.02
    max_hold_force_n: float | None = None
    max_grip_slip_m: float = 0.03

    def __post_init__(self):
        real_arg("success_climb", self.climb_m, lambda v: v > 0, "a positive height (m)")
        real_arg("success_margin", self.past_change_m, lambda v: v >= 0, "a height >= 0 (m)")
        real_arg("resume_climb", self.resume_climb_m, lambda v: v > 0, "a positive height (m)")
        if self.max_hold_force_n is not None:
            real_arg("max_safe_hold_force", self.max_hold_force_n, lambda v: v > 0, "a positive force (N)")
        real_arg("max_grip_slip", self.max_grip_slip_m, lambda v: v > 0, "a positive length (m)")

    def hold_force_limit(self, grip: str) -> float:
        """The force limit (N) for a hold of ``grip``."""
        if self.max_hold_force_n is not None:
            return self.max_hold_force_n
        return ISO_TS_15066_HAND_N if grip == "hand" else VISE_MAX_HOLD_FORCE_N


class Goal:
    """One episode's goal, tracked step by step (built at reset from the context and the hold's times)."""

    def __init__(self, criteria: SuccessCriteria, context, com_height0_m: float, hold_start_s: float | None,
                 hold_duration_s: float | None):
        self.criteria = criteria
        self._height0 = com_height0_m
        top = context.goal_height_m
        self._past = None if top is None else top + criteria.past_change_m
        self._release = None if context.hold is None else hold_start_s + hold_duration_s
        self._force_limit = None if context.hold is None else criteria.hold_force_limit(context.hold.grip)
        self._climb = criteria.climb_m if (top is None and context.hold is None) else None
        self.hold_start_s = None if hold_start_s is None else float(hold_start_s)
        self.passed = self._past is None
        self.climbed = self._climb is None
        self.resumed = self._release is None
        self.within_limits = True
        self.height_at_release: float | None = None
        self.peak_hold_force_n = self.worst_slip_m = 0.0
        self.reached = False

    def step(self, truth) -> bool:
        """Update with one step's truth; return True on the step the goal is first reached."""
        z = truth.com_height_m
        if not self.climbed and z - self._height0 >= self._climb:
            self.climbed = True
        if not self.passed and z >= self._past:
            self.passed = True
        if self._release is not None:
            self.peak_hold_force_n = max(self.peak_hold_force_n, truth.hold_force_n)
            self.worst_slip_m = max(self.worst_slip_m, abs(truth.hold_slip_m))
            if self.peak_hold_force_n > self._force_limit or self.worst_slip_m > self.criteria.max_grip_slip_m:
                self.within_limits = False
            if self.height_at_release is None and truth.time_s >= self._release - 1e-9:
                self.height_at_release = z
            if (not self.resumed and self.height_at_release is not None
                    and z - self.height_at_release >= self.criteria.resume_climb_m):
                self.resumed = True
        was = self.reached
        self.reached = self.climbed and self.passed and self.resumed and self.within_limits
        return self.reached and not was

    def info(self) -> dict:
        """The goal's ``info`` entries: ``goal_reached`` (latched), ``peak_holding_force`` (N),
        ``hold_start`` (s, or None without a hold) and ``peak_grip_slip`` (m); the hand's are 0 without one."""
        return {"goal_reached": self.reached, "peak_holding_force": self.peak_hold_force_n,
                "hold_start": self.hold_start_s, "peak_grip_slip": self.worst_slip_m}
