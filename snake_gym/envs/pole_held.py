"""``SnakeGym/PoleHeld-v0``: climb, be held by a hand for a while, and resume when let go."""

from __future__ import annotations

import numpy as np

from snake_gym.envs.snake_pole_env import SnakePoleEnv
from snake_gym.pole import PoleProfile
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
    least ``resume_climb`` (m).

    ## Arguments

    | name | type | default | meaning |
    |---|---|---|---|
    | ``pole_diameter`` | float | 0.10 | pole diameter (m) |
    | ``hold_start`` | float | 4.0 | when the hand closes (s after reset) |
    | ``hold_duration`` | float | 3.0 | how long it holds (s) |
    | ``hold_link`` | int | 0 | the link it holds (0 = head, at the bottom; up to 16) |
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
        if not (np.isfinite(pole_diameter) and pole_diameter > 0):
            raise ValueError(f"pole_diameter must be positive and finite (m), got {pole_diameter!r}")
        if not (np.isfinite(hold_start) and hold_start >= 0):
            raise ValueError(f"hold_start must be finite and >= 0 (s), got {hold_start!r}")
        if not (np.isfinite(hold_duration) and hold_duration > 0):
            raise ValueError(f"hold_duration must be positive and finite (s), got {hold_duration!r}")
        if not (np.isfinite(episode_duration) and episode_duration > hold_start + hold_duration):
            raise ValueError(f"episode_duration must exceed hold_start + hold_duration "
                             f"({hold_start + hold_duration} s), got {episode_duration!r}")
        if hold_grip not in ("full", "translation"):
            raise ValueError(f"hold_grip must be 'full' or 'translation', got {hold_grip!r}")
        if not (isinstance(hold_link, (int, np.integer)) and 0 <= hold_link <= 16):
            raise ValueError(f"hold_link must be an integer link index 0-16, got {hold_link!r}")
        for name, value in (("max_safe_hold_force", max_safe_hold_force), ("resume_climb", resume_climb)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")
        self.pole_diameter = float(pole_diameter)
        self.max_safe_hold_force, self.resume_climb = float(max_safe_hold_force), float(resume_climb)
        hold = HoldConfig(link=int(hold_link), grip=hold_grip, start_s=float(hold_start),
                          duration_s=float(hold_duration))
        super().__init__(PoleProfile.constant(self.pole_diameter), episode_duration=episode_duration, hold=hold,
                         **kwargs)

    def _task_reset(self, truth) -> None:
        self._peak_hold_force = 0.0
        self._height_at_release = None

    def _task_step(self, truth, info: dict) -> bool:
        self._peak_hold_force = max(self._peak_hold_force, truth.hold_force_n)
        hold = self.sim.config.hold
        if self._height_at_release is None and truth.time_s >= hold.start_s + hold.duration_s - 1e-9:
            self._height_at_release = truth.com_height_m
        info["peak_holding_force"] = self._peak_hold_force
        return (self._height_at_release is not None and self._peak_hold_force <= self.max_safe_hold_force
                and truth.com_height_m - self._height_at_release >= self.resume_climb)
