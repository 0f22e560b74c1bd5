"""The gait-parameter extended Kalman filter (Rollinson & Choset 2013, section III-B).

State ``x = (phi, A, nu, phi_dot, A_dot, nu_dot)`` (rad, rad, rad/joint and their rates per second).

* **Process model** (eq. 8-10): ``alpha += alpha_dot dt`` then ``alpha_dot *= lam``, so
  ``F = [[I, dt I], [0, lam I]]``.  ``lam`` (the paper's lambda, 0.95; it reports 0.5-1.0 all working) pulls
  the rates towards zero, which steadies the estimate when the world suddenly reshapes the robot.  As in the
  paper it is a decay *per step*: at another feedback rate the decay per second changes with it.
* **Process noise** (eq. 11-12): white noise of intensity ``psi_i`` (rad^2/s^3 for phi and A, (rad/joint)^2/s^3
  for nu) drives each rate and reaches its parameter by integration, giving per parameter the block
  ``psi_i [[dt^3/3, dt^2/2], [dt^2/2, dt]]``.  F and Q are rebuilt from every step's measured ``dt``.
* **Measurement** (eq. 13-16): the joint angles predicted by :class:`~snake_gym.gait.HelixGait`, with the
  analytic Jacobian ``H = [d theta / d alpha, 0]`` and ``R = sigma I``.  ``sigma`` is the *variance* (rad^2)
  of each joint encoder's error, as the paper's "uncertainty of our joint angle encoders": its 1e-4 means a
  standard deviation of 0.01 rad.  Use :meth:`GaitEKF.from_encoder_std` to give a standard deviation instead.

Numerical care: the update is computed in the three gait parameters' space, not the joints' (the push-through
identity, :meth:`GaitEKF._updated`): one 3 x 3 LU solve whose matrix has every eigenvalue at least ``sigma``,
instead of a solve with the n x n innovation covariance, with the same result; the covariance update is the
Joseph form, which stays symmetric positive definite for any gain,
so the low-amplitude gate below is safe; ``phi`` is kept unwrapped.  The state is mapped to
the canonical domain ``A > 0``, ``|nu| < pi/2`` by the gait's exact symmetries
(:func:`~snake_gym.gait.canonical_alpha`), after predictions as after updates, so the filter cannot settle on a
twin of the true shape; :attr:`GaitEstimate.twin_mapped` says when that happened.  Below
``min_amplitude`` the robot is nearly straight and ``phi`` and ``nu`` are unobservable (their best standard
deviation grows as 1/A), so their update is switched off while the predicted ``|A|`` is below it; ``A`` is
still updated.

Every public method validates its input before touching the state and commits only a result that is finite
and positive definite: a :class:`ValueError` leaves the filter exactly as it was.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

from snake_gym._fast import all_finite
from snake_gym.gait import HALF_PI, HelixGait, canonical_alpha

#: Process noise intensities (psi_phi, psi_A, psi_nu).  psi_phi is ten times the paper's upper value 1e-2 so
#: that a 1 rad/s roll lags by well under the position-compliance offset (lag against psi_phi is measured by
#: ``probes/bench_ekf.py --lag``); psi_A and psi_nu sit in the paper's 1e-2..1e-3 range.
DEFAULT_PSI = (1e-1, 1e-2, 1e-3)
#: Encoder variance (rad^2): the paper's sigma = 1e-4, i.e. 0.01 rad standard deviation.
DEFAULT_SIGMA = 1e-4
#: The paper's rate decay per step.
DEFAULT_LAMBDA = 0.95
#: Standard deviations of the default initial covariance, for a start seeded by the commanded gait:
#: (phi, A, nu) in rad, rad, rad/joint, then their rates per second.
DEFAULT_INITIAL_STD = (0.5, 0.2, 0.05, 1.0, 0.3, 0.05)
#: Amplitude (rad) below which phi and nu are not updated.
DEFAULT_MIN_AMPLITUDE = 0.05

_OBSERVABLE_ONLY_AT_AMPLITUDE = np.array([0, 2, 3, 5])  # phi, nu and their rates


def _frozen(a: np.ndarray) -> np.ndarray:
    """``a`` made read-only (a new array the filter owns), so that estimates can share it without copies."""
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class GaitEstimate:
    """One estimate of the gait state (its arrays are read-only).

    Attributes:
        alpha: ``(phi, A, nu)`` (rad, rad, rad/joint), shape ``(3,)``; ``phi`` unwrapped.
        alpha_dot: their rates (per second), shape ``(3,)``.
        cov: covariance of ``(alpha, alpha_dot)``, shape ``(6, 6)``.
        nis: normalised innovation squared of the last update (chi-square with ``n_joints`` degrees of freedom
            when the filter is consistent); ``nan`` if the estimate has not seen a measurement.
        twin_mapped: True if the last step left the canonical domain and was mapped back to the twin inside
            it.  The shape is unchanged but ``phi`` jumps (by pi, or to ``pi - phi`` with its rate reversed):
            a controller that commands offsets from ``phi`` should re-seed its own phase when this is set.  It
            happens only near ``A = 0`` or ``|nu| = pi/2``, far from any climbing gait.
    """

    alpha: np.ndarray
    alpha_dot: np.ndarray
    cov: np.ndarray
    nis: float
    twin_mapped: bool = False

    @property
    def state(self) -> np.ndarray:
        """``(phi, A, nu, phi_dot, A_dot, nu_dot)``, shape ``(6,)``."""
        return np.concatenate([self.alpha, self.alpha_dot])

    @property
    def std(self) -> np.ndarray:
        """Standard deviation of each state component, shape ``(6,)``."""
        return np.sqrt(np.diag(self.cov))


def _as_psi(psi) -> np.ndarray:
    arr = np.asarray(psi, dtype=float)
    if arr.size == 1:
        arr = np.full(3, float(arr.reshape(())))
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"psi must be one or three finite non-negative numbers, got {psi!r}")
    return arr


class GaitEKF:
    """Extended Kalman filter over helix gait parameters, fed with measured joint angles.

    Args:
        gait: the gait model, defining the number of joints.
        lam: decay of the rates per step, in (0, 1].
        psi: process noise intensities, a scalar or ``(psi_phi, psi_A, psi_nu)``.
        sigma: joint-encoder error *variance* (rad^2), the diagonal of R.
        min_amplitude: amplitude (rad) below which phi and nu are not updated.

    Example:
        >>> ekf = GaitEKF(HelixGait(16))
        >>> est = ekf.reset([0.0, 1.2, 0.3])
        >>> est = ekf.step(measured_angles, dt=0.05)  # doctest: +SKIP
    """

    def __init__(
        self,
        gait: HelixGait,
        lam: float = DEFAULT_LAMBDA,
        psi=DEFAULT_PSI,
        sigma: float = DEFAULT_SIGMA,
        min_amplitude: float = DEFAULT_MIN_AMPLITUDE,
    ):
        if not isinstance(gait, HelixGait):
            raise TypeError(f"gait must be a HelixGait, got {type(gait).__name__}")
        if not (np.isfinite(lam) and 0.0 < lam <= 1.0):
            raise ValueError(f"lam must lie in (0, 1], got {lam!r}")
        if not (np.isfinite(sigma) and sigma > 0.0):
            raise ValueError(f"sigma (encoder variance, rad^2) must be positive and finite, got {sigma!r}")
        if not (np.isfinite(min_amplitude) and min_amplitude >= 0.0):
            raise ValueError(f"min_amplitude must be non-negative, got {min_amplitude!r}")
        self.gait = gait
        self.lam = float(lam)
        self.psi = _as_psi(psi)
        self._sigma = float(sigma)
        self.min_amplitude = float(min_amplitude)
        self._eye6 = np.eye(6)
        # F = F0 + dt F1 and Q = dt^3/3 Q3 + dt^2/2 Q2 + dt Q1 (eq. 8-12): the parts that do not depend on dt.
        p, r = np.arange(3), np.arange(3, 6)  # indices of the parameters and of their rates
        self._F0, self._F1 = self._eye6.copy(), np.zeros((6, 6))
        self._F0[r, r] = self.lam
        self._F1[p, r] = 1.0
        self._Q3, self._Q2, self._Q1 = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
        self._Q3[p, p] = self.psi
        self._Q2[p, r] = self._Q2[r, p] = self.psi
        self._Q1[r, r] = self.psi
        self._Jy = np.empty((gait.n_joints, 4))
        self._rhs = np.zeros((3, 7))  # right-hand sides of the update's solve: [A, b, I]
        self._rhs[:, 4:] = np.eye(3)
        self._last_dt, self._last_FQ = None, None
        self._x: np.ndarray | None = None
        self._P: np.ndarray | None = None
        self._nis = float("nan")
        self._twin_mapped = False
        self._no_innovation = _frozen(np.full(gait.n_joints, np.nan))
        self._innovation = self._no_innovation

    @property
    def sigma(self) -> float:
        """Encoder variance (rad^2) on R's diagonal; fixed at construction."""
        return self._sigma

    @classmethod
    def from_encoder_std(cls, gait: HelixGait, encoder_std_rad: float, **kwargs) -> "GaitEKF":
        """Build a filter from the encoders' standard deviation (rad) rather than their variance."""
        return cls(gait, sigma=float(encoder_std_rad) ** 2, **kwargs)

    # ------------------------------------------------------------------ state
    def reset(self, alpha0, alpha_dot0=None, P0=None) -> GaitEstimate:
        """Start the filter at ``alpha0 = (phi, A, nu)``, best seeded from the commanded gait.

        Args:
            alpha0: initial gait parameters; must satisfy ``A > 0`` and ``|nu| < pi/2`` (a twin outside that
                domain describes the same shape, so it is refused rather than silently mapped).
            alpha_dot0: initial rates, default zeros (give the commanded phi rate if the gait is rolling).
            P0: initial covariance ``(6, 6)``, symmetric positive definite; default
                ``diag(DEFAULT_INITIAL_STD) ** 2``.
        """
        alpha0 = self._finite_vector(alpha0, 3, "alpha0")
        if not alpha0[1] > 0.0:
            raise ValueError(f"alpha0 amplitude A must be > 0 (A <= 0 is a twin of (phi + pi, -A, nu)), got {alpha0[1]}")
        if not abs(alpha0[2]) < HALF_PI:
            raise ValueError(f"alpha0 nu must satisfy |nu| < pi/2 (others are twins of a shape inside), got {alpha0[2]}")
        alpha_dot0 = np.zeros(3) if alpha_dot0 is None else self._finite_vector(alpha_dot0, 3, "alpha_dot0")
        if P0 is None:
            P0 = np.diag(np.square(DEFAULT_INITIAL_STD))
        else:
            P0 = np.array(P0, dtype=float)
            if P0.shape != (6, 6):
                raise ValueError(f"P0 must have shape (6, 6), got {P0.shape}")
            self._check_covariance(P0, "P0")
        self._x = _frozen(np.concatenate([alpha0, alpha_dot0]))
        self._P = _frozen(0.5 * (P0 + P0.T))
        self._nis = float("nan")
        self._twin_mapped = False
        self._innovation = self._no_innovation
        return self.estimate

    @property
    def estimate(self) -> GaitEstimate:
        """The current estimate: read-only views of the filter's state, which every step replaces rather than
        changes, so an estimate never changes after it is returned (copy its arrays to modify them)."""
        self._require_reset()
        return GaitEstimate(self._x[:3], self._x[3:], self._P, self._nis, self._twin_mapped)

    # ------------------------------------------------------------------ model
    def transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Process Jacobian ``F`` and process noise ``Q`` (both ``(6, 6)``) for a step of ``dt`` seconds."""
        dt = self._check_dt(dt)
        F = self._F0 + dt * self._F1
        Q = (dt**3 / 3.0) * self._Q3 + (dt**2 / 2.0) * self._Q2 + dt * self._Q1
        return F, Q

    def predict(self, dt: float) -> GaitEstimate:
        """Advance the state ``dt`` seconds without a measurement (e.g. a dropped sample)."""
        self._require_reset()
        x, P = self._predicted(dt)
        self._commit(x, P, float("nan"))
        return self.estimate

    def update(self, theta_measured, use=None) -> GaitEstimate:
        """Correct the state with measured joint angles (rad, shape ``(n_joints,)``), without advancing time.

        ``use``: a boolean mask of the joints to correct with (default all); the others are left out of the
        update as if not measured (a stuck or dead encoder) and may be NaN.  ``innovation`` is still computed
        for every joint whose angle is finite, so a monitor can tell when a left-out encoder recovers.
        """
        self._require_reset()
        theta, use = self._check_theta(theta_measured, use)
        self._commit(*self._updated(self._x, self._P, theta, use))
        return self.estimate

    def step(self, theta_measured, dt: float, use=None) -> GaitEstimate:
        """Predict ``dt`` seconds ahead, then update with the joint angles measured at the new time (``use``:
        as for :meth:`update`)."""
        self._require_reset()
        theta, use = self._check_theta(theta_measured, use)
        x, P = self._predicted(dt)
        self._commit(*self._updated(x, P, theta, use))
        return self.estimate

    @property
    def innovation(self) -> np.ndarray:
        """The last update's residual per joint, measured minus predicted angle (rad; NaN for a joint whose
        angle was not finite, and all NaN before the first update or after a prediction alone)."""
        return self._innovation

    def _transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`transition`, built once for a run of steps of one ``dt`` (a feedback loop runs at one period)."""
        if dt != self._last_dt:
            self._last_FQ, self._last_dt = self.transition(dt), dt
        return self._last_FQ

    def _predicted(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        F, Q = self._transition(dt)
        return F @ self._x, F @ self._P @ F.T + Q

    def _updated(self, x: np.ndarray, P: np.ndarray, theta: np.ndarray,
                 use: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        """The EKF update (eq. 13-16), computed in the three gait parameters' space instead of the joints'.

        With ``H = [J, 0]`` and ``R = sigma I`` the textbook update needs ``S = J P_aa J^T + sigma I`` (n x n)
        and its solve.  The push-through identity ``J^T S^-1 = B^-1 J^T`` with ``B = J^T J P_aa + sigma I``
        (3 x 3) gives every term from ``A = J^T J`` and ``b = J^T y`` alone:
        ``K y = P_xa B^-1 b``, ``K J = P_xa B^-1 A``, ``K K^T = P_xa B^-1 A B^-T P_xa^T`` and
        ``y^T S^-1 y = (y.y - b^T P_aa B^-1 b) / sigma``.  Exact algebra (tests/test_ekf.py checks it against
        the n x n form); it costs a third as much at 16 joints.  ``B``'s eigenvalues are those of
        ``P_aa^1/2 A P_aa^1/2 + sigma I``, at least ``sigma``, so the solve is always defined.
        """
        predicted, J = self.gait.angles_and_jacobian(x[:3])
        Jy = self._Jy  # [J, y]: one product gives A = J^T J, b = J^T y and y.y
        Jy[:, :3] = J
        np.subtract(theta, predicted, out=Jy[:, 3])
        innovation = Jy[:, 3].copy()
        innovation[~np.isfinite(innovation)] = np.nan
        if use is not None:  # a left-out joint's row is zero: exactly as if it had not been measured
            Jy[~use] = 0.0
        G = Jy.T @ Jy
        P_xa = P[:, :3]  # (6, 3): only the parameters' columns take part, H = [J, 0]
        P_aa = P_xa[:3]
        B = G[:3, :3] @ P_aa
        B.flat[::4] += self._sigma
        rhs = self._rhs
        rhs[:, :4] = G[:3]
        *_, solved, info = lapack.dgesv(B, rhs)  # B^-1 [A, b, I]; LAPACK directly: numpy's solve costs 4x
        if info != 0:
            raise ValueError(f"innovation covariance is singular (LAPACK dgesv info {info})")
        Binv_A, Binv_b, Binv = solved[:, :3], solved[:, 3], solved[:, 4:]
        nis = float((G[3, 3] - G[3, :3] @ (P_aa @ Binv_b)) / self._sigma)
        if abs(x[1]) < self.min_amplitude:
            P_xa = P_xa.copy()
            P_xa[_OBSERVABLE_ONLY_AT_AMPLITUDE] = 0.0  # the gain's rows for phi, nu and their rates
        x_new = x + P_xa @ Binv_b
        IKH = self._eye6.copy()
        IKH[:, :3] -= P_xa @ Binv_A
        KKt = P_xa @ (Binv_A @ Binv.T) @ P_xa.T
        P_new = IKH @ P @ IKH.T + self._sigma * KKt  # Joseph form, R = sigma I
        return x_new, P_new, nis, innovation

    def _commit(self, x: np.ndarray, P: np.ndarray, nis: float, innovation: np.ndarray | None = None) -> None:
        twin = not (x[1] >= 0.0 and abs(x[2]) <= HALF_PI)
        if twin:  # map to the canonical twin: same shape; rates and covariance follow the map's signs
            alpha_c, sign = canonical_alpha(x[:3])
            d = np.concatenate([sign, sign])
            x = np.concatenate([alpha_c, sign * x[3:]])
            P = d[:, None] * P * d[None, :]
        P = 0.5 * (P + P.T)
        if not all_finite(x):
            raise ValueError(f"the update produced a non-finite state {x}; the filter state is unchanged")
        if not (all_finite(P) and lapack.dpotrf(P)[1] == 0):  # Cholesky succeeds: positive definite
            raise ValueError("the updated covariance is not positive definite or not finite; the filter "
                             "state is unchanged")
        self._x, self._P, self._nis, self._twin_mapped = _frozen(x), _frozen(P), nis, twin
        self._innovation = self._no_innovation if innovation is None else _frozen(innovation)

    # ------------------------------------------------------------------ checks
    def _require_reset(self) -> None:
        if self._x is None:
            raise RuntimeError("call reset(alpha0) before using the filter")

    def _check_theta(self, theta, use=None) -> tuple[np.ndarray, np.ndarray | None]:
        n = self.gait.n_joints
        if use is None:
            return self._finite_vector(theta, n, "theta_measured"), None
        use = np.asarray(use)
        if use.shape != (n,) or use.dtype != bool:
            raise ValueError(f"use must be a boolean mask of shape ({n},), got {use.dtype} {use.shape}")
        if not use.any():
            raise ValueError("use leaves out every joint: with no measurement, call predict(dt) instead")
        arr = np.asarray(theta, dtype=float)
        if arr.shape != (n,):
            raise ValueError(f"theta_measured must have shape ({n},), got {arr.shape}")
        bad = np.flatnonzero(use & ~np.isfinite(arr))
        if bad.size:
            raise ValueError(f"theta_measured has non-finite entries at used joints {bad.tolist()}: "
                             f"{arr[bad].tolist()}")
        return arr, use.copy()

    @staticmethod
    def _finite_vector(value, length: int, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (length,):
            raise ValueError(f"{name} must have shape ({length},), got {arr.shape}")
        if not all_finite(arr):
            bad = np.flatnonzero(~np.isfinite(arr))
            raise ValueError(f"{name} has non-finite entries at indices {bad.tolist()}: {arr[bad].tolist()}")
        return arr  # callers never keep it: the state is built by concatenation

    @staticmethod
    def _check_dt(dt) -> float:
        dt = float(dt)
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a positive finite number of seconds, got {dt!r}")
        return dt

    @staticmethod
    def _check_covariance(P: np.ndarray, name: str) -> None:
        if not np.all(np.isfinite(P)):
            raise ValueError(f"{name} has non-finite entries")
        if not np.allclose(P, P.T, rtol=1e-9, atol=1e-12):
            raise ValueError(f"{name} is not symmetric")
        try:
            np.linalg.cholesky(P)
        except np.linalg.LinAlgError:
            raise ValueError(f"{name} is not positive definite") from None
