"""Watching the gait EKF's feedback: encoders to leave out, and a filter that has diverged.

Two monitors, both fed after every filter update, neither touching the filter itself (the control loop acts
on what they say, :class:`snake_gym.control_loop.GaitControlLoop`):

* :class:`EncoderMonitor`: an encoder is *left out* (the filter updates without it,
  :meth:`GaitEKF.update <snake_gym.estimation.ekf.GaitEKF.update>`'s ``use``) when it reads no number, when
  its reading has not moved at all over the last ``window`` readings (stuck or dead: a working encoder's
  noise always moves it), or when its innovation (measured minus predicted angle) has a root mean square over
  the window above ``encoder_gate_rad`` and ``outlier_ratio`` times the median joint's (an encoder that
  moves but lies).  It comes back once it reads numbers that move and its RMS innovation, still computed
  against the prediction, is under ``recover_rad``.  The outlier test is set beyond what the simulated poles
  do to a healthy joint: the shape is never an exact helix, and where the pole forces it one joint's RMS
  innovation reached 0.64 rad, 12.6 times the median's (IV-A at the widening shoulder; IV-A and IV-B on
  PoleClimb, PoleTransition, PoleHeld and PoleWidening, seed 100000), and 0.78 rad, 17 times the median's
  (the learned ``widening_taper_ppo`` at the top of the widening taper; a first gate of 0.5 rad left that
  healthy joint out for about a second in 3 of 20 episodes).  The gate is 1 rad; stuck and dead encoders
  are caught by the flat-line test whatever their residual.  ``tests/test_faults.py`` checks that no encoder
  is ever left out without a fault.
* :class:`DivergenceMonitor`: an update whose normalised innovation squared (NIS) per joint used exceeds
  ``nis_per_joint_limit`` is refused (the loop keeps the prediction, as for a dropped sample): garbage in the
  stream does not pull the estimate, and so the commands, with it.  ``nis_window`` refusals in a row mean the
  filter has diverged, and the loop re-initialises it at the commanded gait.  On the simulated poles the
  shape is never an exact helix, so the NIS is far above its chi-square mean (16 for 16 joints): per joint
  and update it stayed under 330 (IV-A and IV-B on PoleClimb, PoleTransition, PoleHeld and PoleWidening,
  seed 100000); the first update on a corrupted stream (angles drawn over the joint range) gave over 1200.

The thresholds are in :class:`FaultMonitorConfig`; the numbers above are from this simulator, and a real
robot's residuals should be measured before they are trusted there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FaultMonitorConfig:
    """Thresholds of the residual monitors (module docstring).

    Attributes:
        window: updates over which an encoder's RMS innovation is taken (20 Hz: 0.5 s).
        encoder_gate_rad: RMS innovation (rad) above which an encoder may be left out...
        outlier_ratio: ...if it is also this many times the median joint's.
        recover_rad: RMS innovation (rad) below which a left-out encoder comes back.
        nis_window: refused updates in a row after which the filter has diverged (20 Hz: 1 s).
        nis_per_joint_limit: NIS per joint used above which an update is refused.
    """

    window: int = 10
    encoder_gate_rad: float = 1.0
    outlier_ratio: float = 15.0
    recover_rad: float = 0.25
    nis_window: int = 20
    nis_per_joint_limit: float = 1000.0

    def __post_init__(self):
        for name in ("window", "nis_window"):
            value = getattr(self, name)
            if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 1):
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        for name in ("encoder_gate_rad", "outlier_ratio", "recover_rad", "nis_per_joint_limit"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if self.recover_rad > self.encoder_gate_rad:
            raise ValueError(f"recover_rad ({self.recover_rad}) must not exceed encoder_gate_rad "
                             f"({self.encoder_gate_rad}): a left-out encoder must be able to come back")


class EncoderMonitor:
    """Which encoders the filter should use, from their readings and innovations (module docstring).

    It runs at every control period, so its history is kept in place: the last ``window`` squared innovations
    as one ``(window, n_joints)`` array in time order (shifted by a row per update, so that their mean sums in
    the order a list of them would), and, per joint, how many readings in a row have equalled the one before
    (a flat line is ``window`` equal readings, so the readings themselves need not be kept).
    """

    def __init__(self, n_joints: int, config: FaultMonitorConfig | None = None):
        self.config = config or FaultMonitorConfig()
        self.n_joints = int(n_joints)
        self.reset()

    def reset(self) -> None:
        """Forget the history: every encoder is used again."""
        n, window = self.n_joints, self.config.window
        self._squares = np.empty((window, n))
        self._n_squares = 0
        self._last_reading = np.full(n, np.nan)
        self._equal_run = np.zeros(n, dtype=np.int64)  # readings in a row equal to the one before
        self._n_readings = 0
        self._flat_now = np.zeros(n, dtype=bool)
        self._use = np.ones(n, dtype=bool)
        self._left_out: tuple[int, ...] = ()

    @property
    def use(self) -> np.ndarray:
        """The mask of the encoders to update with (a copy)."""
        return self._use.copy()

    @property
    def left_out(self) -> tuple[int, ...]:
        """The joints currently left out."""
        return self._left_out

    def _set_use(self, use: np.ndarray) -> None:
        self._use = use
        self._left_out = () if use.all() else tuple(int(j) for j in np.flatnonzero(~use))

    def check_reading(self, theta) -> np.ndarray:
        """Record a reading and return the mask for its update: a joint that reads no number is left out at
        once, and one whose reading has not changed at all over the last ``window`` readings (flat-lined: a
        working encoder's noise always moves it) too."""
        theta = np.asarray(theta, dtype=float)
        run = self._equal_run
        equal = theta == self._last_reading  # False for NaN, and for the first reading
        run += 1
        run[~equal] = 0
        self._last_reading = theta.copy()
        self._n_readings += 1
        # Flat: every reading in the window (the last min(count, window)) equals the latest, and it is a number.
        in_window = min(self._n_readings, self.config.window)
        self._flat_now = (run >= in_window - 1) & np.isfinite(theta)
        use = self._use & np.isfinite(theta)
        if self._n_readings >= self.config.window:
            use &= ~self._flat_now
        self._set_use(use)
        return self.use

    def observe(self, innovation) -> np.ndarray:
        """Record one update's innovations (rad; NaN where a joint read nothing) and return the mask for the
        next update: a joint whose RMS innovation over the window is above ``encoder_gate_rad`` and
        ``outlier_ratio`` times the median joint's is left out; a left-out joint comes back once it reads
        numbers that move and its RMS innovation is under ``recover_rad``."""
        y = np.asarray(innovation, dtype=float)
        squares, window = self._squares, self.config.window
        if self._n_squares < window:
            squares[self._n_squares] = np.where(np.isfinite(y), y * y, np.inf)
            self._n_squares += 1
            if self._n_squares < window:
                return self.use
        else:
            squares[:-1] = squares[1:]
            squares[-1] = np.where(np.isfinite(y), y * y, np.inf)
        rms = np.sqrt(np.add.reduce(squares, axis=0) / window)  # np.mean's sum and division, without its wrapper
        median = _median(rms.tolist())
        outlier = (rms > self.config.encoder_gate_rad) & (rms > self.config.outlier_ratio * median)
        healthy = (rms < self.config.recover_rad) & ~self._flat_now
        use = np.where(self._use, ~outlier, healthy)
        if not use.any():  # every encoder out is no measurement at all: trust them all again
            use[:] = True
        self._set_use(use)
        return self.use


def _median(values: list[float]) -> float:
    """The median as ``np.median`` computes it (the mean of the two middle values for an even count), for a
    short list without NaN."""
    s = sorted(values)
    k = len(s) // 2
    return s[k] if len(s) % 2 else (s[k - 1] + s[k]) / 2


class DivergenceMonitor:
    """Gating of the filter's updates by their NIS, and divergence from a run of refused ones (module
    docstring)."""

    def __init__(self, config: FaultMonitorConfig | None = None):
        self.config = config or FaultMonitorConfig()
        self.reset()

    def reset(self) -> None:
        """Forget the history (after the filter has been re-initialised)."""
        self.refused_in_a_row = 0

    def accept(self, nis: float, n_used: int) -> bool:
        """Whether an update of NIS ``nis`` over ``n_used`` joints is believed: False when its NIS per joint
        exceeds ``nis_per_joint_limit`` (the loop then keeps the prediction instead)."""
        ok = not (np.isfinite(nis) and n_used > 0 and nis / n_used > self.config.nis_per_joint_limit)
        self.refused_in_a_row = 0 if ok else self.refused_in_a_row + 1
        return ok

    @property
    def diverged(self) -> bool:
        """``nis_window`` updates in a row have been refused: the filter no longer explains the robot."""
        return self.refused_in_a_row >= self.config.nis_window
