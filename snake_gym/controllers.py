"""The paper's gait-space controllers (Rollinson & Choset 2013, section III-C and IV).

Each controller maps the EKF's gait estimate to a commanded gait ``alpha_cmd = (phi, A, nu)``:

* :class:`OpenLoop`: the commanded gait ignores the estimate: ``phi`` advances at ``phi_rate`` (rad/s),
  ``A`` and ``nu`` stay as set.
* :class:`CurvatureCompliance` (eq. 18, experiment IV-A): ``A_cmd = A_est + rho_A``; ``phi`` open loop at
  ``phi_rate``; ``nu`` as set.
* :class:`PositionCompliance` (eq. 18-19, experiment IV-B): ``A_cmd = A_est + rho_A`` and
  ``phi_cmd = phi_est + rho_phi``; ``nu`` as set.

Offsets are in rad (see :mod:`snake_gym.gait` for the paper's numbers in that unit).  Controllers are plain
objects with ``reset(alpha0)`` and ``command(estimate, dt_s)``; the environments' baseline policies wrap them.
Commands are not clamped: an amplitude beyond the joint range is clipped joint by joint by the servos (the
simulator clips to the range), which flattens the crests of the commanded sine.  These controllers keep the
placement ``nu`` and ignore ``GaitEstimate.twin_mapped``: a climbing gait stays far from ``A = 0`` and
``|nu| = pi/2``, where the estimate can be mapped to its twin, and the flag is there for controllers that go
near them.
"""

from __future__ import annotations

import numpy as np

from snake_gym.estimation.ekf import GaitEstimate
from snake_gym.gait import PAPER_RHO_A, PAPER_RHO_PHI


class _GaitOffsetController:
    """Shared state: the commanded gait, starting at the placement gait plus ``amplitude_offset``."""

    def __init__(self, amplitude_offset: float):
        self.amplitude_offset = float(amplitude_offset)
        self._alpha: np.ndarray | None = None

    def reset(self, alpha0) -> np.ndarray:
        """Start from ``alpha0`` (the gait the robot was placed with); returns the first command."""
        self._alpha = np.asarray(alpha0, dtype=float) + np.array([0.0, self.amplitude_offset, 0.0])
        return self._alpha.copy()

    def command(self, estimate: GaitEstimate, dt_s: float) -> np.ndarray:
        """The commanded gait ``(phi, A, nu)`` for the next control period of ``dt_s`` seconds."""
        raise NotImplementedError


class OpenLoop(_GaitOffsetController):
    """Open-loop rolling at ``phi_rate`` (rad/s) with a fixed amplitude ``amplitude_offset`` above the start."""

    def __init__(self, phi_rate: float = 1.0, amplitude_offset: float = PAPER_RHO_A):
        super().__init__(amplitude_offset)
        self.phi_rate = float(phi_rate)

    def command(self, estimate: GaitEstimate, dt_s: float) -> np.ndarray:
        self._alpha[0] += self.phi_rate * dt_s
        return self._alpha.copy()


class CurvatureCompliance(_GaitOffsetController):
    """``A_cmd = A_est + rho_A`` with open-loop ``phi`` at ``phi_rate`` (rad/s)."""

    def __init__(self, rho_a: float = PAPER_RHO_A, phi_rate: float = 1.0):
        super().__init__(rho_a)
        self.rho_a = float(rho_a)
        self.phi_rate = float(phi_rate)

    def command(self, estimate: GaitEstimate, dt_s: float) -> np.ndarray:
        self._alpha[0] += self.phi_rate * dt_s
        self._alpha[1] = estimate.alpha[1] + self.rho_a
        return self._alpha.copy()


class PositionCompliance(_GaitOffsetController):
    """``A_cmd = A_est + rho_A`` and ``phi_cmd = phi_est + rho_phi``.

    The default ``rho_phi`` = :data:`~snake_gym.gait.PAPER_RHO_PHI` = 0.05 rad is the paper's number read in
    radians, the reading the simulated hold supports (README); read in cycles it would be
    ``PAPER_RHO_PHI_RAD`` = 0.314 rad."""

    def __init__(self, rho_a: float = PAPER_RHO_A, rho_phi: float = PAPER_RHO_PHI):
        super().__init__(rho_a)
        self.rho_a = float(rho_a)
        self.rho_phi = float(rho_phi)

    def command(self, estimate: GaitEstimate, dt_s: float) -> np.ndarray:
        self._alpha[0] = estimate.alpha[0] + self.rho_phi
        self._alpha[1] = estimate.alpha[1] + self.rho_a
        return self._alpha.copy()
