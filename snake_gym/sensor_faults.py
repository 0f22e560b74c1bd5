"""Faults of the simulated joint feedback: dropped samples, stuck and dead encoders, latency, corruption.

A real snake's encoders drop out and stick; :class:`SensorFaults` puts those faults between the simulator's
encoders (:meth:`SnakePoleSim.measure <snake_gym.sim.SnakePoleSim.measure>`) and the filter, in the control
loop (:class:`snake_gym.control_loop.GaitControlLoop`), which handles each:

==============================  ==========================================================================
fault                           what the loop does
==============================  ==========================================================================
a dropped sample                the filter predicts through it (no update); ``info["sample_dropped"]``
a stuck encoder                 (repeats the angle it read when it stuck) left out of the update once its
                                reading has not moved for 10 readings, back when it moves again and its
                                residual is small; ``info["encoders_left_out"]``
a dead encoder                  (reads ``dead_reading_rad``, or NaN: nothing) left out likewise; a NaN at once
a burst of latency              the angles reported are ``latency_periods`` control periods old; nothing
                                detects it (``info["feedback_delay_periods"]`` says it is on)
a corrupted stream              (garbage angles) each update's NIS is beyond belief, so it is refused and the
                                prediction kept (``info["update_refused"]``); after 1 s of refusals the
                                filter is re-initialised at the commanded gait (``info["estimator_reset"]``)
==============================  ==========================================================================

Times are simulated seconds from the episode's start; a fault is active on ``[from_s, until_s)``.  Drops are
drawn per period from the loop's generator, seeded from the episode's seed, so an episode repeats exactly.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np


def _window_ok(start: float, end: float) -> bool:
    return math.isfinite(start) and start >= 0 and (end > start)


@dataclass(frozen=True)
class SensorFaults:
    """Which feedback faults to inject (module docstring); the defaults inject none.

    Attributes:
        drop_rate: probability that a control period's sample is lost, in [0, 1).
        stuck_joints: joints whose encoder repeats its last reading on ``[stuck_from_s, stuck_until_s)``.
        dead_joints: joints whose encoder reads ``dead_reading_rad`` on ``[dead_from_s, dead_until_s)``.
        dead_reading_rad: what a dead encoder reads (rad; NaN: no number at all).
        latency_periods: how many control periods old the reported angles are on
            ``[latency_from_s, latency_until_s)``; 0: no burst.
        corrupt_from_s, corrupt_until_s: on ``[from, until)`` every angle reported is garbage, drawn uniformly
            from the joint range +-pi/2 (a corrupted stream); ``until <= from`` (the default): never.
    """

    drop_rate: float = 0.0
    stuck_joints: tuple = ()
    stuck_from_s: float = 0.0
    stuck_until_s: float = math.inf
    dead_joints: tuple = ()
    dead_from_s: float = 0.0
    dead_until_s: float = math.inf
    dead_reading_rad: float = 0.0
    latency_periods: int = 0
    latency_from_s: float = 0.0
    latency_until_s: float = math.inf
    corrupt_from_s: float = 0.0
    corrupt_until_s: float = 0.0

    def __post_init__(self):
        if not (isinstance(self.drop_rate, (int, float)) and 0.0 <= self.drop_rate < 1.0):
            raise ValueError(f"drop_rate must be a probability in [0, 1), got {self.drop_rate!r}")
        for name in ("stuck_joints", "dead_joints"):
            joints = getattr(self, name)
            if not (isinstance(joints, (tuple, list)) and all(
                    isinstance(j, (int, np.integer)) and not isinstance(j, bool) and j >= 0 for j in joints)):
                raise ValueError(f"{name} must be a tuple of joint indices >= 0, got {joints!r}")
            object.__setattr__(self, name, tuple(int(j) for j in joints))
        if set(self.stuck_joints) & set(self.dead_joints):
            raise ValueError(f"a joint cannot be both stuck and dead: {sorted(set(self.stuck_joints) & set(self.dead_joints))}")
        for prefix in ("stuck", "dead", "latency"):
            start, end = getattr(self, f"{prefix}_from_s"), getattr(self, f"{prefix}_until_s")
            if not (isinstance(start, (int, float)) and isinstance(end, (int, float)) and _window_ok(start, end)):
                raise ValueError(f"{prefix}_from_s and {prefix}_until_s must satisfy 0 <= from < until (s), got "
                                 f"{start!r}, {end!r}")
        if not (isinstance(self.corrupt_from_s, (int, float)) and isinstance(self.corrupt_until_s, (int, float))
                and math.isfinite(self.corrupt_from_s) and self.corrupt_from_s >= 0):
            raise ValueError(f"corrupt_from_s must be a time >= 0 (s) and corrupt_until_s a time, got "
                             f"{self.corrupt_from_s!r}, {self.corrupt_until_s!r}")
        if not (isinstance(self.latency_periods, (int, np.integer)) and not isinstance(self.latency_periods, bool)
                and 0 <= self.latency_periods <= 20):
            raise ValueError(f"latency_periods must be an integer in [0, 20], got {self.latency_periods!r}")
        if not isinstance(self.dead_reading_rad, (int, float)) or math.isinf(self.dead_reading_rad):
            raise ValueError(f"dead_reading_rad must be a finite angle (rad) or NaN, got {self.dead_reading_rad!r}")

    @property
    def any(self) -> bool:
        """Whether any fault is configured."""
        return bool(self.drop_rate or self.stuck_joints or self.dead_joints or self.latency_periods
                    or self.corrupt_until_s > self.corrupt_from_s)

    def check_joints(self, n_joints: int) -> None:
        """Raise ``ValueError`` naming the argument if a faulty joint does not exist on an ``n_joints`` robot."""
        for name in ("stuck_joints", "dead_joints"):
            bad = [j for j in getattr(self, name) if j >= n_joints]
            if bad:
                raise ValueError(f"{name} {bad}: the robot has joints 0-{n_joints - 1}")


class FaultyEncoders:
    """Applies :class:`SensorFaults` to one episode's readings (the control loop owns one)."""

    def __init__(self, faults: SensorFaults, rng: np.random.Generator):
        self.faults, self.rng = faults, rng
        self._history: deque = deque(maxlen=faults.latency_periods + 1)
        self._stuck_value: dict[int, float] = {}

    def read(self, time_s: float, theta: np.ndarray) -> tuple[np.ndarray | None, int]:
        """What the loop receives at ``time_s`` for the encoders' ``theta``: the faulty reading (None if the
        sample was dropped) and how many periods old it is."""
        f = self.faults
        self._history.append(np.array(theta, dtype=float))
        delay = 0
        if f.latency_periods and f.latency_from_s <= time_s < f.latency_until_s:
            delay = min(f.latency_periods, len(self._history) - 1)
        reading = self._history[-1 - delay].copy()
        for j in f.stuck_joints:
            if f.stuck_from_s <= time_s < f.stuck_until_s:
                reading[j] = self._stuck_value.setdefault(j, reading[j])
            else:
                self._stuck_value.pop(j, None)
        if f.dead_joints and f.dead_from_s <= time_s < f.dead_until_s:
            reading[list(f.dead_joints)] = f.dead_reading_rad
        if f.corrupt_from_s <= time_s < f.corrupt_until_s:
            reading = self.rng.uniform(-math.pi / 2, math.pi / 2, reading.size)
        if f.drop_rate and self.rng.random() < f.drop_rate:
            return None, delay
        return reading, delay
