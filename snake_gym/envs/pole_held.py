"""``SnakeGym/PoleHeld-v0``: climb, be held by a hand for a while, and resume when let go."""

from __future__ import annotations

from snake_gym.envs.arguments import int_arg, real_arg
from snake_gym.envs.snake_pole_env import SnakePoleEnv
from snake_gym.pole import PoleProfile
from snake_gym.robot import SnakeRobotConfig
from snake_gym.sim import HoldConfig


class PoleHeldEnv(SnakePoleEnv):
    """Climb a constant pole while a hand holds the robot mid-climb (Rollinson & Choset 2013, experiment IV-B).

    ## Description

    As :class:`~snake_gym.envs.pole_climb.PoleClimbEnv`, but from ``hold_start`` for ``hold_duration``
    seconds a hand grips link ``hold_link`` (by default link 0, the lowest module) where it is, and then lets
    go.  A compliant robot comes to a halt against the hand, pushing gently, and climbs on once released; an
    open-loop one fights the hand and unwinds (paper Fig. 6).  While held, ``reward_hold`` charges the force
    the hand must supply (``info["holding_force"]``, N).  The hand is stiff: the held point moves under a
    millimetre (``snake_gym.sim.HoldConfig``).

    ## Success

    ``info["is_success"]``, decided once the hand has let go: the robot has not fallen, the largest holding
    force was at most ``max_safe_hold_force`` (N), and since the release the centre of mass has climbed at
    least ``resume_climb`` (m).  ``info["peak_holding_force"]`` is the largest holding force so far (N).  The
    default 300 N lies between what position compliance needs to be held here (about 220 N at most) and what
    open loop pulls (480-750 N; README); it is not a figure for what a human hand can safely take.  The
    modelled hand also resists the roll with tens of N m, far more than a hand round a module could.

    ## Arguments

    | name | type | default | meaning |
    |---|---|---|---|
    | ``pole_diameter`` | float | 0.10 | pole diameter (m) |
    | ``hold_start`` | float | 4.0 | when the hand closes (s after reset) |
    | ``hold_duration`` | float | 3.0 | how long it holds (s) |
    | ``hold_link`` | int | 0 | the link it holds (0 = head, at the bottom; up to ``n_joints``, 16) |
    | ``hold_grip`` | str | ``"full"`` | ``"full"`` (position and orientation) or ``"translation"`` (a point) |
    | ``episode_duration`` | float | 10.0 | time limit (s); must leave time after the hold |
    | ``max_safe_hold_force`` | float | 300.0 | largest holding force (N) a success allows |
    | ``resume_climb`` | float | 0.02 | climb after release (m) a success needs |

    and every argument of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.

    ## Version History

    * v0: initial release.
    """

    def __init__(self, pole_diameter: float = 0.10, *, hold_start: float = 4.0, hold_duration: float = 3.0,
                 hold_link: int = 0, hold_grip: str = "full", episode_duration: float = 10.0,
                 max_safe_hold_force: float = 300.0, resume_climb: float = 0.02, **kwargs):
        self.pole_diameter = real_arg("pole_diameter", pole_diameter, lambda v: v > 0, "a positive diameter (m)")
        hold_start = real_arg("hold_start", hold_start, lambda v: v >= 0, "a time >= 0 (s)")
        hold_duration = real_arg("hold_duration", hold_duration, lambda v: v > 0, "a positive time (s)")
        real_arg("episode_duration", episode_duration, lambda v: v > hold_start + hold_duration,
                 f"longer than hold_start + hold_duration ({hold_start + hold_duration} s)")
        if "hold" in kwargs:
            raise ValueError("hold is set from hold_start, hold_duration, hold_link and hold_grip; do not pass it")
        if hold_grip not in ("full", "translation"):
            raise ValueError(f"hold_grip must be 'full' or 'translation', got {hold_grip!r}")
        n_joints = (kwargs.get("robot") or SnakeRobotConfig()).n_joints
        hold_link = int_arg("hold_link", hold_link, lambda v: 0 <= v <= n_joints,
                            f"an integer link index 0-{n_joints}")
        self.max_safe_hold_force = real_arg("max_safe_hold_force", max_safe_hold_force, lambda v: v > 0,
                                            "a positive force (N)")
        self.resume_climb = real_arg("resume_climb", resume_climb, lambda v: v > 0, "a positive height (m)")
        hold = HoldConfig(link=hold_link, grip=hold_grip, start_s=hold_start, duration_s=hold_duration)
        self._peak_hold_force = 0.0
        super().__init__(PoleProfile.constant(self.pole_diameter), episode_duration=episode_duration, hold=hold,
                         **kwargs)

    def _task_reset(self, truth) -> None:
        self._peak_hold_force = 0.0
        self._height_at_release = None

    def _task_info(self) -> dict:
        return {"peak_holding_force": self._peak_hold_force}

    def _task_step(self, truth) -> bool:
        self._peak_hold_force = max(self._peak_hold_force, truth.hold_force_n)
        hold = self.sim.config.hold
        if self._height_at_release is None and truth.time_s >= hold.start_s + hold.duration_s - 1e-9:
            self._height_at_release = truth.com_height_m
        return (self._height_at_release is not None and self._peak_hold_force <= self.max_safe_hold_force
                and truth.com_height_m - self._height_at_release >= self.resume_climb)
