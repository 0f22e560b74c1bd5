"""The environments' reward: what a user of a pole-climbing snake wants, term by term.

Every control step of ``dt`` seconds pays the sum of five terms, each returned on its own in ``info`` under
the name given here (they sum to the reward exactly):

=================  ==============================================================  =========================
``reward_climb``   ``climb_reward_weight * (h_t - h_{t-1}) / dt``: rise of the      climb (telescopes to the
                   centre of mass (m/s)                                             net height gained)
``reward_grip``    ``grip_reward`` while the robot is on the pole, 0 on the step    keep the grip
                   it falls
``reward_energy``  ``-energy_cost_weight * sum_j tau_j^2 * dt``, ``tau_j`` the       spend little energy
                   motor torque (N m): the copper loss of a DC motor goes as its
                   current squared, which is proportional to its torque; holding a
                   squeeze costs it even when nothing moves ("most of the energy
                   is used to keep the grip", method.md section 4)
``reward_torque``  ``-torque_cost_weight * mean_j s_j`` with ``s_j =                stay within the torque
                   clip((|u_j| / u_peak - 0.8) / 0.2, 0, 1)``, ``u_j`` the servo's  limits
                   torque command: 0 below 80 % of peak, 1 when saturated
``reward_hold``    ``-hold_force_cost_weight * F_hand`` (N) while a hand holds the  push gently when held
                   robot, else 0                                                    (the paper's "safe for
                                                                                    human contact")
=================  ==============================================================  =========================

The default weights make the terms comparable for the paper's controllers on a 10 cm pole (measured with
``python scripts/bench_env.py --reward``): a 3 cm/s climb earns 0.3 a step, the grip 0.1, the squeeze costs
about 0.01-0.02, and a hand holding against 200 N costs 0.4 a step (the open loop's 500-750 N costs 1-1.5).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

#: Names of the terms, in the order they are summed.
REWARD_TERMS = ("reward_climb", "reward_grip", "reward_energy", "reward_torque", "reward_hold")
#: Fraction of the peak servo torque above which :data:`REWARD_TERMS`' torque term starts to cost.
TORQUE_SOFT_LIMIT = 0.8


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (see the module docstring for the formulas and units)."""

    climb_reward_weight: float = 10.0
    grip_reward: float = 0.1
    energy_cost_weight: float = 0.002
    torque_cost_weight: float = 0.5
    hold_force_cost_weight: float = 0.002

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{f.name} must be finite and >= 0, got {value!r}")


def reward_terms(weights: RewardWeights, *, height_gain_m: float, dt_s: float, on_pole: bool,
                 motor_torque_nm: np.ndarray, servo_torque_nm: np.ndarray, peak_torque_nm: float,
                 hold_force_n: float) -> dict[str, float]:
    """The reward's terms for one control step, keyed by :data:`REWARD_TERMS` (Python floats)."""
    saturation = np.clip((np.abs(servo_torque_nm) / peak_torque_nm - TORQUE_SOFT_LIMIT) / (1 - TORQUE_SOFT_LIMIT),
                         0.0, 1.0)
    return {
        "reward_climb": float(weights.climb_reward_weight * height_gain_m / dt_s),
        "reward_grip": float(weights.grip_reward) if on_pole else 0.0,
        "reward_energy": float(-weights.energy_cost_weight * np.dot(motor_torque_nm, motor_torque_nm) * dt_s),
        "reward_torque": float(-weights.torque_cost_weight * saturation.mean()),
        "reward_hold": float(-weights.hold_force_cost_weight * hold_force_n),
    }
