"""The paper's gait-space controllers (Rollinson & Choset 2013, section III-C and IV), as offset laws.

A controller here says which offsets ``(rho_A, rho_phi)`` it commands each control period and what they are
added to (``phase_reference``, ``amplitude_reference``); :func:`snake_gym.control_loop.commanded_gait`, the
one command law, turns them into the commanded gait.  These are the laws' one definition: the
:mod:`baselines` policies of the same names are these controllers held as an environment action, and a
learned policy in an environment commands the robot through the same code.

* :class:`OpenLoop`: ``phi`` advances at ``phi_rate`` (rad/s) and ``A`` stays ``rho_a`` above the
  placement amplitude, whatever the robot feels; ``nu`` as placed.
* :class:`CurvatureCompliance` (eq. 18, experiment IV-A): ``A_cmd = A_est + rho_A``; ``phi`` open loop at
  ``phi_rate``; ``nu`` as placed.
* :class:`PositionCompliance` (eq. 18-19, experiment IV-B): ``A_cmd = A_est + rho_A`` and
  ``phi_cmd = phi_est + rho_phi``; ``nu`` as placed.

Offsets are in rad (see :mod:`snake_gym.gait` for the paper's numbers in that unit).  Inside a pipe the command
law turns both offsets' signs over (:mod:`snake_gym.control_loop`): "above the placement" is then below it,
the press opening the coil, and a positive ``phi_rate`` still climbs.  Commands are not
clamped (:mod:`snake_gym.control_loop`).  These controllers keep the placement ``nu`` and ignore
``GaitEstimate.twin_mapped``: a climbing gait stays far from ``A = 0`` and ``|nu| = pi/2``, where the estimate
can be mapped to its twin.
"""

from __future__ import annotations

import math

from snake_gym.estimation.ekf import GaitEstimate
from snake_gym.gait import PAPER_RHO_A, PAPER_RHO_PHI


def _finite(name: str, value) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


class GaitOffsetController:
    """Constant offsets: ``rho_a`` (rad) on the amplitude reference, ``rho_phi`` (rad; with
    ``phase_reference="command"``, ``phi_rate`` rad/s times the period) on the phase reference.

    Attributes:
        phase_reference, amplitude_reference: what the offsets are added to (:mod:`snake_gym.control_loop`).
    """

    phase_reference = "estimate"
    amplitude_reference = "estimate"

    def __init__(self, rho_a: float, rho_phi: float = 0.0, phi_rate: float = 0.0):
        self.rho_a = _finite("rho_a", rho_a)
        self.rho_phi = _finite("rho_phi", rho_phi)
        self.phi_rate = _finite("phi_rate", phi_rate)

    def offsets(self, estimate: GaitEstimate | None, dt_s: float) -> tuple[float, float]:
        """``(rho_a, rho_phi)`` (rad) for the next control period of ``dt_s`` seconds, from the latest estimate."""
        if self.phase_reference == "command":
            return self.rho_a, self.phi_rate * dt_s
        return self.rho_a, self.rho_phi

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(rho_a={self.rho_a!r}, rho_phi={self.rho_phi!r}, phi_rate={self.phi_rate!r}, "
                f"phase_reference={self.phase_reference!r}, amplitude_reference={self.amplitude_reference!r})")


class OpenLoop(GaitOffsetController):
    """Open-loop rolling at ``phi_rate`` (rad/s) with a fixed amplitude ``rho_a`` above the placement."""

    phase_reference = "command"
    amplitude_reference = "placement"

    def __init__(self, phi_rate: float = 1.0, rho_a: float = PAPER_RHO_A):
        super().__init__(rho_a, phi_rate=phi_rate)

    @property
    def amplitude_offset(self) -> float:
        """The fixed amplitude above the placement's (rad): ``rho_a``."""
        return self.rho_a


class CurvatureCompliance(GaitOffsetController):
    """``A_cmd = A_est + rho_A`` with open-loop ``phi`` at ``phi_rate`` (rad/s)."""

    phase_reference = "command"

    def __init__(self, rho_a: float = PAPER_RHO_A, phi_rate: float = 1.0):
        super().__init__(rho_a, phi_rate=phi_rate)


class PositionCompliance(GaitOffsetController):
    """``A_cmd = A_est + rho_A`` and ``phi_cmd = phi_est + rho_phi``.

    The default ``rho_phi`` = :data:`~snake_gym.gait.PAPER_RHO_PHI` = 0.05 rad is the paper's number read in
    radians, the reading the simulated hold supports (the docs); read in cycles it would be
    ``PAPER_RHO_PHI_RAD`` = 0.314 rad."""

    def __init__(self, rho_a: float = PAPER_RHO_A, rho_phi: float = PAPER_RHO_PHI):
        super().__init__(rho_a, rho_phi=rho_phi)
