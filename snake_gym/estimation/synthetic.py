"""Synthetic joint-angle logs of a rolling helix, for demonstrating and testing the estimator without physics.

The default trajectory is the one the estimator meets while climbing: ``phi`` rolls at a steady rate while the
amplitude rises smoothly, as the shape tightens when the pole narrows (10 cm -> 5 cm in the paper's Fig. 5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snake_gym.gait import HelixGait


@dataclass(frozen=True)
class RollingHelixLog:
    """A synthetic log: time stamps ``t`` (s, ``(K,)``), noisy joint angles ``theta`` (rad, ``(K, n)``), the
    true gait parameters ``alpha`` (``(K, 3)``) and their rates ``alpha_dot`` (``(K, 3)``)."""

    t: np.ndarray
    theta: np.ndarray
    alpha: np.ndarray
    alpha_dot: np.ndarray


def rolling_helix(
    gait: HelixGait,
    rng: np.random.Generator,
    *,
    duration_s: float = 20.0,
    rate_hz: float = 20.0,
    dt_jitter: float = 0.1,
    phi0: float = 0.0,
    phi_rate: float = 1.0,
    amplitude_start: float = 1.1,
    amplitude_end: float = 1.35,
    transition_time_s: float = 10.0,
    transition_width_s: float = 1.0,
    nu: float = 0.3,
    noise_std_rad: float = 0.01,
) -> RollingHelixLog:
    """A helix rolling at ``phi_rate`` (rad/s) whose amplitude moves from ``amplitude_start`` to
    ``amplitude_end`` (rad) as ``tanh`` around ``transition_time_s``, sampled at ``rate_hz`` with time stamps
    jittered by up to ``dt_jitter`` of a period (real feedback is not perfectly periodic) and Gaussian encoder
    noise of ``noise_std_rad``.  All randomness comes from ``rng``."""
    period = 1.0 / rate_hz
    n = int(round(duration_s * rate_hz))
    dt = period * (1.0 + dt_jitter * rng.uniform(-1.0, 1.0, size=n))
    t = np.cumsum(dt)
    s = (t - transition_time_s) / transition_width_s
    half_range = 0.5 * (amplitude_end - amplitude_start)
    amp = amplitude_start + half_range * (1.0 + np.tanh(s))
    amp_dot = half_range / transition_width_s / np.cosh(s) ** 2
    alpha = np.column_stack([phi0 + phi_rate * t, amp, np.full(n, nu)])
    alpha_dot = np.column_stack([np.full(n, phi_rate), amp_dot, np.zeros(n)])
    theta = gait.angles(alpha) + noise_std_rad * rng.standard_normal((n, gait.n_joints))
    return RollingHelixLog(t=t, theta=theta, alpha=alpha, alpha_dot=alpha_dot)
