"""One-off least-squares fit of helix gait parameters to a single set of joint angles.

The EKF needs a start near the truth (method.md section 3: a 0.1 rad/joint error in nu sent 13 % of runs to a
wrong solution).  When no commanded gait is known, e.g. on a log from a real robot, this fit supplies it: a grid
over ``phi`` and ``nu`` restricted to the canonical domain ``|nu| < pi/2`` (where ``A`` is solved in closed
form, since the angles are linear in it), then Levenberg-Marquardt refinement.  The fit is also the reference the
filter is scored against in simulation ("the gait fitted to the true angles").
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from snake_gym.gait import HALF_PI, TWO_PI, HelixGait, canonical_alpha


@dataclass(frozen=True)
class GaitFit:
    """Result of :func:`fit_gait`: ``alpha = (phi, A, nu)`` in the canonical domain and the RMS residual (rad)."""

    alpha: np.ndarray
    rms_rad: float


@functools.lru_cache(maxsize=16)
def _grid(n_joints: int, n_phi: int, n_nu: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The search grid ``(G, 3)``, its unit-amplitude shapes ``(G, n)`` and their squared norms (shared,
    read-only: the grid depends only on the sizes)."""
    phi = np.linspace(0.0, TWO_PI, n_phi, endpoint=False)
    nu = np.linspace(-HALF_PI, HALF_PI, n_nu + 2)[1:-1]
    grid = np.stack(np.meshgrid(phi, np.ones(1), nu, indexing="ij"), axis=-1).reshape(-1, 3)
    basis = HelixGait(n_joints).angles(grid)
    norms = np.maximum(np.einsum("ij,ij->i", basis, basis), 1e-12)
    for arr in (grid, basis, norms):
        arr.setflags(write=False)
    return grid, basis, norms


def fit_gait(gait: HelixGait, theta, n_phi: int = 72, n_nu: int = 90, iterations: int = 20) -> GaitFit:
    """Fit ``(phi, A, nu)`` to joint angles ``theta`` (rad, shape ``(n_joints,)``); ``phi`` in ``[0, 2 pi)``."""
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (gait.n_joints,) or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta must be {gait.n_joints} finite joint angles, got shape {theta.shape}")
    grid, basis, norms = _grid(gait.n_joints, int(n_phi), int(n_nu))
    amp = basis @ theta / norms
    cost = np.sum((theta - amp[:, None] * basis) ** 2, axis=1)
    best = int(np.argmin(cost))
    alpha = np.array([grid[best, 0], amp[best], grid[best, 2]])
    alpha, _ = canonical_alpha(alpha)
    damping = 1e-6
    for _ in range(iterations):  # Levenberg-Marquardt refinement from the grid point
        pred, J = gait.angles_and_jacobian(alpha)
        r = theta - pred
        step = np.linalg.solve(J.T @ J + damping * np.eye(3), J.T @ r)
        trial, _ = canonical_alpha(alpha + step)
        if np.sum((theta - gait.angles(trial)) ** 2) < np.sum(r**2):
            alpha, damping = trial, damping * 0.3
            if np.max(np.abs(step)) < 1e-12:
                break
        else:
            damping *= 10.0
    alpha[0] %= TWO_PI
    return GaitFit(alpha=alpha, rms_rad=float(np.sqrt(np.mean((theta - gait.angles(alpha)) ** 2))))
