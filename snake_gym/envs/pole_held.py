"""``SnakeGym/PoleHeld-v0``: climb, be held by a hand for a while, and resume when let go."""

from __future__ import annotations

from snake_gym.envs.arguments import config_arg, int_arg, real_arg, robot_kwarg
from snake_gym.envs.snake_pole_env import SnakePoleEnv
from snake_gym.pole import PoleProfile
from snake_gym.robot import SnakeRobotConfig
from snake_gym.hand import HumanHand
from snake_gym.sim import HOLD_GRIPS, HoldConfig

#: ISO/TS 15066:2016 (collaborative robots), Annex A: the largest quasi-static contact force its body model
#: allows on the hand and fingers (N), the success limit on the force a person's hand feels.
ISO_TS_15066_HAND_N = 140.0
#: The vise's success limit (N): between what position compliance needs to be held by it (about 220 N at
#: most) and what open loop pulls (480-750 N; README).  Not a figure for what a person can take.
VISE_MAX_HOLD_FORCE_N = 300.0


class PoleHeldEnv(SnakePoleEnv):
    """Climb a constant pole while a person's hand holds the robot mid-climb (Rollinson & Choset 2013,
    experiment IV-B).

    ## Description

    As :class:`~snake_gym.envs.pole_climb.PoleClimbEnv`, but for ``hold_duration`` seconds from a start drawn
    per episode from ``hold_start`` (``self.np_random``; ``info["hold_start"]``; the hand closes at the first
    control period starting at or after it), a hand grips link
    ``hold_link`` (by default link 0, the lowest module) where it is, then lets go.  By default the hand is a
    person's (``hold_grip="hand"``, :mod:`snake_gym.hand`): a compliant arm and a friction grip of finite
    squeeze, in which the module can slip and turn.  The task is priced on what the person feels
    (:mod:`snake_gym.envs.reward`): the force the arm supplies over time (``reward_hold``), the largest force
    felt (``reward_hold_peak``) and the rubbing of the module slipping and turning in the grip
    (``reward_grip_slip``).  A robot that pushes gently when held and climbs when free scores best: measured
    on the default hand (README), the paper's position compliance (rho_phi = 0.05 rad) returns more than
    curvature compliance with an open-loop phase and than position compliance at 0.314 rad, though both
    climb further.  ``hold_grip="vise"`` is the vise of the paper experiments (a weld to a fixed point),
    against which position compliance halts and open loop falls.

    ## Success

    ``info["is_success"]``, decided once the hand has let go: the robot has not fallen, the largest force the
    hand felt was at most ``max_safe_hold_force`` (N), the module never slipped more than ``max_grip_slip`` (m)
    along its axis in the grip (out of the palm), and since the release the centre of mass has climbed at
    least ``resume_climb`` (m).  ``info["peak_holding_force"]`` is the largest force felt so far (N),
    ``info["peak_grip_slip"]`` the largest slip (m).  The default force limit for a hand is 140 N, ISO/TS 15066's
    quasi-static limit for the hand and fingers; for a vise it is 300 N, which lies between what position
    compliance needs to be held by it (about 220 N) and what open loop pulls (480-750 N), and is not a figure
    for a person.  No torque limit is checked: no standard gives one for a hand turning a cylinder, and the
    grip itself limits the torque felt (the reward prices the turning instead).  The default ``max_grip_slip``
    of 3 cm (half a palm's width) is an assumption.

    ## Arguments

    | name | type | default | meaning |
    |---|---|---|---|
    | ``pole_diameter`` | float | 0.10 | pole diameter (m) |
    | ``hold_start`` | float or (low, high) | (3.0, 5.0) | when the hand closes (s after reset), or the range it is drawn from |
    | ``hold_duration`` | float | 3.0 | how long it holds (s) |
    | ``hold_link`` | int | 0 | the link it holds (0 = head, at the bottom; up to ``n_joints``, 16) |
    | ``hold_grip`` | str | ``"hand"`` | ``"hand"`` (a person's), ``"vise"`` (position and orientation held rigidly) or ``"translation"`` (of a point) |
    | ``hand`` | :class:`~snake_gym.hand.HumanHand`, dict or None | None | the hand's parameters (None: the defaults) |
    | ``episode_duration`` | float | 10.0 | time limit (s); must leave time after the latest hold |
    | ``max_safe_hold_force`` | float or None | None | largest force felt (N) a success allows; None: 140 for a hand, 300 for a vise |
    | ``max_grip_slip`` | float | 0.03 | largest slip of the module along its axis in the grip (m) a success allows |
    | ``resume_climb`` | float | 0.02 | climb after release (m) a success needs |

    and every argument of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.

    ## Version History

    * v0: initial release; the person's hand, the drawn hold start and the hand's reward terms came later in
      v0 (the vise and a fixed 4 s start are ``hold_grip="vise", hold_start=4.0``).
    """

    def __init__(self, pole_diameter: float = 0.10, *, hold_start: float | tuple[float, float] = (3.0, 5.0),
                 hold_duration: float = 3.0, hold_link: int = 0, hold_grip: str = "hand",
                 hand: HumanHand | None = None, episode_duration: float = 10.0,
                 max_safe_hold_force: float | None = None, max_grip_slip: float = 0.03,
                 resume_climb: float = 0.02, **kwargs):
        self.pole_diameter = real_arg("pole_diameter", pole_diameter, lambda v: v > 0, "a positive diameter (m)")
        if isinstance(hold_start, (tuple, list)):
            if len(hold_start) != 2:
                raise ValueError(f"hold_start must be a time or a (low, high) range (s), got {hold_start!r}")
            low = real_arg("hold_start", hold_start[0], lambda v: v >= 0, "a time or range >= 0 (s)")
            high = real_arg("hold_start", hold_start[1], lambda v: v >= low, "a range (low, high) with low <= high")
        else:
            low = high = real_arg("hold_start", hold_start, lambda v: v >= 0, "a time >= 0 (s)")
        self.hold_start_range = (low, high)
        hold_duration = real_arg("hold_duration", hold_duration, lambda v: v > 0, "a positive time (s)")
        # The hand closes, and so lets go, at a control period's boundary: allow one period (the longest a
        # drawn feedback rate can give, 1/16 s) after the latest release.
        latest_release = high + hold_duration + 1.0 / 16.0
        real_arg("episode_duration", episode_duration, lambda v: v > latest_release,
                 f"longer than the latest hold_start + hold_duration + one control period ({latest_release:g} s)")
        if "hold" in kwargs:
            raise ValueError("hold is set from hold_start, hold_duration, hold_link, hold_grip and hand; "
                             "do not pass it")
        if hold_grip not in HOLD_GRIPS:
            raise ValueError(f"hold_grip must be one of {HOLD_GRIPS}, got {hold_grip!r}")
        hand = config_arg("hand", hand, HumanHand)
        robot_kwarg(kwargs)  # a dict from a config becomes the robot it describes
        n_joints = (kwargs.get("robot") or SnakeRobotConfig()).n_joints
        hold_link = int_arg("hold_link", hold_link, lambda v: 0 <= v <= n_joints,
                            f"an integer link index 0-{n_joints}")
        if max_safe_hold_force is None:
            max_safe_hold_force = ISO_TS_15066_HAND_N if hold_grip == "hand" else VISE_MAX_HOLD_FORCE_N
        self.max_safe_hold_force = real_arg("max_safe_hold_force", max_safe_hold_force, lambda v: v > 0,
                                            "a positive force (N)")
        self.max_grip_slip = real_arg("max_grip_slip", max_grip_slip, lambda v: v > 0, "a positive length (m)")
        self.resume_climb = real_arg("resume_climb", resume_climb, lambda v: v > 0, "a positive height (m)")
        hold = HoldConfig(link=hold_link, grip=hold_grip, start_s=low, duration_s=hold_duration,
                          hand=hand if hand is not None else HumanHand())
        self._peak_hold_force = self._worst_slip = 0.0
        super().__init__(PoleProfile.constant(self.pole_diameter), episode_duration=episode_duration, hold=hold,
                         **kwargs)

    def _placement_error(self, err: ValueError) -> str:
        return f"pole_diameter = {self.pole_diameter} m cannot be wrapped: {err}"

    def _draw_hold_start(self, rng) -> float:
        low, high = self.hold_start_range
        return low if high == low else float(low + (high - low) * rng.random())

    def _task_reset(self, truth) -> None:
        self._peak_hold_force = self._worst_slip = 0.0
        self._height_at_release = None

    def _task_info(self) -> dict:
        return {"peak_holding_force": self._peak_hold_force, "hold_start": self.sim.hold_start_s,
                "peak_grip_slip": self._worst_slip}

    def _task_step(self, truth) -> bool:
        self._peak_hold_force = max(self._peak_hold_force, truth.hold_force_n)
        self._worst_slip = max(self._worst_slip, abs(truth.hold_slip_m))
        release = self.sim.hold_start_s + self.sim.config.hold.duration_s
        if self._height_at_release is None and truth.time_s >= release - 1e-9:
            self._height_at_release = truth.com_height_m
        return (self._height_at_release is not None and self._peak_hold_force <= self.max_safe_hold_force
                and self._worst_slip <= self.max_grip_slip
                and truth.com_height_m - self._height_at_release >= self.resume_climb)
