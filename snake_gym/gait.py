"""Gait functions: joint angles from a few gait parameters.

This module is the single place where gait parameters become joint angles.  The simulator, the estimator
and the controllers all call it, so a change of convention here changes everything consistently.

Conventions (stated once for the whole package)
-----------------------------------------------
* **Units.**  SI throughout; every angle, phase and rate is in radians (rad, rad/s, rad/joint).
* **Joint numbering.**  Joints are numbered ``n = 0, 1, ..., n_joints - 1`` from the head.  Even ``n`` are
  *lateral* joints (they bend in the robot's lateral plane, about the body z axis), odd ``n`` are *dorsal*
  joints (about the body y axis).  The paper numbers modules from 1 with lateral on the odd numbers, so its
  module ``m`` is our joint ``n = m - 1``; that only shifts ``phi`` by ``nu``.
* **Helix gait** (Rollinson & Choset 2013, eq. 3-4), ``alpha = (phi, A, nu)``::

      theta_n = A sin(phi + nu n)            lateral (even n)
      theta_n = A sin(phi + nu n + pi/2)     dorsal  (odd n)

  ``A`` (rad) acts like curvature, ``nu`` (rad/joint) like torsion, ``phi`` (rad) is the temporal position:
  advancing it rolls the body inside the fixed helix.
* **The paper's numbers.**  The paper says "temporal position modulo 1 can be thought of as the phase within
  the gait cycle", i.e. its ``phi`` is measured in *cycles*.  We read its other phase-like numbers in the same
  unit: ``nu = 0.015`` cycles/module = 0.0942 rad/joint and ``rho_phi = 0.05`` cycles = 0.314 rad.  Read as
  radians, ``nu = 0.015`` would twist the whole 16-joint body by only 0.24 rad: no helix wraps a pole with
  that.  The amplitude offset ``rho_A = 0.1`` is an angle and stays 0.1 rad.  The constants below carry
  both forms.  What the simulation shows (docs/paper.md, "The paper's units"): only the cycles reading of ``nu``
  makes a helix, though the paper's value belongs to its own robot; for ``rho_phi`` the radian reading
  (0.05 rad) climbs and is held with the least force, while 0.314 rad pushes a hand with about 500 N.
* **Canonical domain.**  The helix gait has exact twins (same joint angles, different parameters), derived
  for this numbering and checked in ``tests/test_gait.py``:

  - ``(phi, A, nu) -> (phi + pi, -A, nu)``
  - ``(phi, A, nu) -> (pi - phi, A, pi - nu)``   (a reflection about ``nu = pi/2``)
  - ``nu -> nu + 2 pi``

  so every shape has a representative with ``A >= 0`` and ``|nu| <= pi/2``, unique inside (``A > 0``,
  ``|nu| < pi/2``; on the boundary the twins meet); :func:`canonical_alpha` maps any parameters there.  ``phi`` is never wrapped: wrap only to display or compare (:func:`wrap_angle`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi
HALF_PI = 0.5 * np.pi

#: The paper's spatial frequency for its 5-10 cm poles, read in cycles per module (see module docstring).
PAPER_NU_CYCLES = 0.015
#: The paper's position-compliance offset, read in cycles.
PAPER_RHO_PHI_CYCLES = 0.05


def cycles_to_rad(cycles):
    """Convert a phase in gait cycles (the paper's "temporal position modulo 1") to radians."""
    return TWO_PI * np.asarray(cycles, dtype=float)


#: ``PAPER_NU_CYCLES`` in this package's unit: 0.0942 rad/joint.
PAPER_NU_RAD = float(cycles_to_rad(PAPER_NU_CYCLES))
#: ``PAPER_RHO_PHI_CYCLES`` in this package's unit: 0.314 rad.
PAPER_RHO_PHI_RAD = float(cycles_to_rad(PAPER_RHO_PHI_CYCLES))

#: The project's reading of the paper's controller offsets, in radians, used as the defaults of its controllers
#: and environments: ``rho_A = 0.1`` rad, and ``rho_phi = 0.05`` read as radians, the reading under which the
#: simulated hold halts with the least force (docs/paper.md, "The paper's units"); the cycles reading is
#: :data:`PAPER_RHO_PHI_RAD`.
PAPER_RHO_A = 0.1  # an amplitude, so an angle in radians in either reading
PAPER_RHO_PHI = 0.05


def wrap_angle(angle):
    """Wrap angles to ``[-pi, pi)``; for display and comparison only, never inside the filter."""
    return (np.asarray(angle, dtype=float) + np.pi) % TWO_PI - np.pi


def lateral_mask(n_joints: int) -> np.ndarray:
    """Boolean mask of the lateral joints (even indices) of an ``n_joints`` chain."""
    return np.arange(n_joints) % 2 == 0


def canonical_alpha(alpha) -> tuple[np.ndarray, np.ndarray]:
    """Map helix parameters to their unique twin with ``A >= 0`` and ``|nu| <= pi/2``.

    Args:
        alpha: ``(phi, A, nu)``, shape ``(3,)``.

    Returns:
        ``(alpha_c, sign)``: the canonical parameters and the per-parameter sign (shape ``(3,)``, entries
        +-1) of the linear part of the map, so rates transform as ``alpha_dot_c = sign * alpha_dot`` and a
        covariance ``P`` over ``(alpha, alpha_dot)`` as ``D P D`` with ``D = diag(sign, sign)``.
    """
    phi, amp, nu = (float(v) for v in np.asarray(alpha, dtype=float).reshape(3))
    sign = np.ones(3)
    if abs(nu) > np.pi:
        nu = (nu + np.pi) % TWO_PI - np.pi  # nu -> nu + 2 pi k is exact; phi untouched
    if amp < 0.0:
        phi, amp = phi + np.pi, -amp
        sign[1] = -1.0
    if nu > HALF_PI:
        phi, nu = np.pi - phi, np.pi - nu
        sign[[0, 2]] *= -1.0
    elif nu < -HALF_PI:
        phi, nu = -np.pi - phi, -np.pi - nu
        sign[[0, 2]] *= -1.0
    return np.array([phi, amp, nu]), sign


class HelixGait:
    """The pole-climbing helix gait (paper eq. 3-4) of an ``n_joints`` chain.

    ``alpha = (phi, A, nu)`` in rad, rad, rad/joint (conventions in the module docstring).  All methods take a
    single ``alpha`` of shape ``(3,)`` or a batch of shape ``(..., 3)`` and return arrays with the same
    leading shape.

    Example:
        >>> gait = HelixGait(16)
        >>> theta = gait.angles([0.0, 1.2, 0.3])          # (16,)
        >>> J = gait.jacobian([[0.0, 1.2, 0.3]] * 5)       # (5, 16, 3)
    """

    def __init__(self, n_joints: int = 16):
        if int(n_joints) != n_joints or n_joints < 4:
            raise ValueError(f"n_joints must be an integer >= 4 (3 gait parameters need more joints), got {n_joints!r}")
        self.n_joints = int(n_joints)
        #: Joint index ``n`` as floats, shape ``(n_joints,)``.
        self.joint_index = np.arange(self.n_joints, dtype=float)
        #: True for lateral joints (even ``n``), False for dorsal.
        self.lateral = lateral_mask(self.n_joints)
        # Dorsal joints run a quarter cycle ahead (eq. 3): the pi/2 phase shift.
        self._phase_offset = np.where(self.lateral, 0.0, HALF_PI)

    def __repr__(self) -> str:
        return f"HelixGait(n_joints={self.n_joints})"

    def _split(self, alpha):
        alpha = np.asarray(alpha, dtype=float)
        if alpha.shape[-1:] != (3,):
            raise ValueError(f"alpha must have shape (3,) or (..., 3) as (phi, A, nu), got shape {alpha.shape}")
        return alpha[..., 0:1], alpha[..., 1:2], alpha[..., 2:3]

    def _phase(self, phi, nu) -> np.ndarray:
        return phi + nu * self.joint_index + self._phase_offset

    def phase(self, alpha) -> np.ndarray:
        """Phase argument of each joint's sine, ``phi + nu n (+ pi/2 on dorsal joints)``, shape ``(..., n)``."""
        phi, _, nu = self._split(alpha)
        return self._phase(phi, nu)

    def angles(self, alpha) -> np.ndarray:
        """Joint angles (rad), shape ``(..., n_joints)``."""
        single = self._single(alpha)
        if single is not None:  # the control loop's case, in as few array operations as possible
            phi, amp, nu = single
            return amp * np.sin(phi + nu * self.joint_index + self._phase_offset)
        phi, amp, nu = self._split(alpha)
        return amp * np.sin(self._phase(phi, nu))

    @staticmethod
    def _single(alpha) -> list[float] | None:
        """``[phi, A, nu]`` as floats if ``alpha`` is one parameter vector (a ``(3,)`` array), else None."""
        if isinstance(alpha, np.ndarray) and alpha.shape == (3,):
            return alpha.tolist()
        return None

    def jacobian(self, alpha) -> np.ndarray:
        """Analytic ``d theta / d alpha``, shape ``(..., n_joints, 3)``; columns are ``phi, A, nu``."""
        return self.angles_and_jacobian(alpha)[1]

    def angles_and_jacobian(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """Angles and Jacobian together, sharing one sin/cos evaluation (the estimator's hot path)."""
        single = self._single(alpha)
        if single is not None:
            phi, amp, nu = single
            arg = phi + nu * self.joint_index + self._phase_offset
        else:
            phi, amp, nu = self._split(alpha)
            arg = self._phase(phi, nu)
        s = np.sin(arg)
        jac = np.empty(arg.shape + (3,))  # columns d/dphi = A cos, d/dA = sin, d/dnu = A cos n
        np.multiply(amp, np.cos(arg), out=jac[..., 0])
        jac[..., 1] = s
        np.multiply(jac[..., 0], self.joint_index, out=jac[..., 2])
        return amp * s, jac

    def as_serpenoid(self, amplitude: float, nu: float, phi_rate: float = 1.0) -> "CompoundSerpenoid":
        """The compound serpenoid that this helix specialises (``beta = 0``, equal amplitudes and spatial
        frequencies on both planes, ``delta = pi/2``), with ``omega = phi_rate`` so that ``phi = omega t``."""
        return CompoundSerpenoid(
            n_joints=self.n_joints,
            amp_lat=amplitude,
            amp_dor=amplitude,
            nu_lat=nu,
            nu_dor=nu,
            omega_lat=phi_rate,
            omega_dor=phi_rate,
            delta=HALF_PI,
        )


@dataclass(frozen=True)
class CompoundSerpenoid:
    """The compound serpenoid curve (paper eq. 1-2), the general form of the helix gait.

    ``theta(n, t) = beta_lat + amp_lat sin(omega_lat t + nu_lat n)`` on lateral (even) joints and
    ``beta_dor + amp_dor sin(omega_dor t + nu_dor n + delta)`` on dorsal (odd) joints.  ``nu`` multiplies
    the joint index (spatial frequency, rad/joint) and ``omega`` multiplies time (temporal frequency,
    rad/s), as in the equations; the paper's prose swaps the two words.  Offsets, amplitudes and ``delta``
    are in rad.
    """

    n_joints: int
    amp_lat: float
    amp_dor: float
    nu_lat: float
    nu_dor: float
    omega_lat: float = 0.0
    omega_dor: float = 0.0
    beta_lat: float = 0.0
    beta_dor: float = 0.0
    delta: float = 0.0

    def angles(self, t) -> np.ndarray:
        """Joint angles (rad) at time ``t`` (s); a scalar ``t`` gives ``(n_joints,)``, shape ``(K,)`` gives
        ``(K, n_joints)``."""
        t = np.asarray(t, dtype=float)[..., None]
        n = np.arange(self.n_joints, dtype=float)
        lat = self.beta_lat + self.amp_lat * np.sin(self.omega_lat * t + self.nu_lat * n)
        dor = self.beta_dor + self.amp_dor * np.sin(self.omega_dor * t + self.nu_dor * n + self.delta)
        return np.where(lateral_mask(self.n_joints), lat, dor)
