"""The scheduled rho: gait offsets that are a small fixed function of the estimate (gain scheduling), a
baseline that adapts to the pole or pipe it reads without learning (issue 36).

A fixed rho applies the same offsets everywhere; told its task, one succeeds on every named task, but no
single one does on all of them.  The scheduled rho reads the task from the observation through six features
and maps them to each offset through a tanh, so that its offsets stay within the environment's bounds:

    action_k = tanh(theta_k . f(observation)),   rho_A = max_rho_a action_0,   rho_phi = max_rho_phi action_1

========================================  ==============================  ==================================
feature ``f_i``                           what it reads                   centre and scale (measured)
========================================  ==============================  ==================================
``1``                                     the law's constant offsets
``inside a pipe``                         the wall element (0 or 1)
``(A_est - 1.1) / 0.25``                  how tightly it wraps (rad)      ``A_est`` 0.92-1.42 rad round poles,
                                                                          0.81-1.13 in pipes
``(nu_est - 0.28) / 0.08``                the helix's pitch (rad/joint)   0.24-0.42 round poles, 0.18-0.25
                                                                          in pipes
``tanh(A_dot_est / 0.03)``                a wrap that loosens or          -0.05 to 0.06 rad/s round poles,
                                          tightens (rad/s): a change      -0.07 to 0.05 in pipes; 0.03 at
                                                                          the 90th percentile
``tanh((s - 0.9) / 0.1)``, ``s =          how fast it rolls the way it    0.74-1.04 rad/s round poles
phi_dot_est (1 - 2 wall)``                climbs (rad/s): held, stalled   (median 0.92), 0.55-1.04 in pipes
                                                                          (median 0.91; saturated below 0.7)
========================================  ==============================  ==================================

The ranges are the 1st and 99th percentiles over the control steps of 12 draws of ``PoleFamily-v1``'s
``train`` split under the best single fixed rho (``python probes/schedule_features.py``: 3473 steps round
poles, 1503 inside pipes, MuJoCo 4.2.0 on the 2-core AMD EPYC); the centres and scales are those rounded.
The law has ``theta``, a ``2 x 6`` matrix: :data:`N_PARAMETERS` = 12 numbers.  With only the constant
feature it is a fixed rho (:meth:`ScheduledRho.constant`); the wall's column lets the pole and the pipe take
other offsets, and the others move the offsets with what the estimate reads.

Its phase reference, like a fixed rho's, is a choice of the environment (``env_kwargs``) and fixed for a
law: ``"command"`` (the best single fixed rho's: ``rho_phi`` is the phase step per control period) or
``"estimate"``.  Its parameters are fitted by CMA-ES (:mod:`baselines.schedule_fit`).
"""

from __future__ import annotations

import math

import numpy as np

from snake_gym.control_loop import check_references
from snake_gym.envs.arguments import real_arg
from snake_gym.envs.config import DEFAULT_MAX_RHO_A, DEFAULT_MAX_RHO_PHI
from snake_gym.envs.outputs import OBSERVATION_ELEMENTS, WALL_INDEX
from snake_gym.world import CONTROL_DT_S

#: The features' names, in the order of ``theta``'s columns (the module docstring's table).
FEATURES = ("1", "inside a pipe", "(A_est - 1.1) / 0.25", "(nu_est - 0.28) / 0.08", "tanh(A_dot_est / 0.03)",
            "tanh((phi_dot_est (1 - 2 wall) - 0.9) / 0.1)")
#: The offsets' names, in the order of ``theta``'s rows.
OFFSETS = ("rho_A", "rho_phi")
#: How many numbers the law has.
N_PARAMETERS = len(OFFSETS) * len(FEATURES)
#: The features' centres and scales (rad, rad/joint, rad/s), from ``probes/schedule_features.py``.
A_CENTRE, A_SCALE = 1.1, 0.25
NU_CENTRE, NU_SCALE = 0.28, 0.08
A_DOT_SCALE = 0.03
ROLL_CENTRE, ROLL_SCALE = 0.9, 0.1
_INDEX = {name: i for i, (name, _) in enumerate(OBSERVATION_ELEMENTS)}


def features(observation) -> np.ndarray:
    """The six features of an observation ``(18,)`` or of a batch ``(n, 18)``: ``(6,)`` or ``(n, 6)``.

    Raises:
        ValueError: not the current observation's length (a model of the 17 elements before the wall element
            has no wall to read), or not 1-D or 2-D.
    """
    obs = np.asarray(observation, dtype=float)
    if obs.ndim not in (1, 2) or obs.shape[-1] != len(OBSERVATION_ELEMENTS):
        raise ValueError(f"observation must be ({len(OBSERVATION_ELEMENTS)},) or (n_envs, "
                         f"{len(OBSERVATION_ELEMENTS)}), got shape {obs.shape}")
    wall = obs[..., WALL_INDEX]
    roll = obs[..., _INDEX["phi_dot_est"]] * (1.0 - 2.0 * wall)
    return np.stack([np.ones_like(wall), wall, (obs[..., _INDEX["A_est"]] - A_CENTRE) / A_SCALE,
                     (obs[..., _INDEX["nu_est"]] - NU_CENTRE) / NU_SCALE,
                     np.tanh(obs[..., _INDEX["A_dot_est"]] / A_DOT_SCALE),
                     np.tanh((roll - ROLL_CENTRE) / ROLL_SCALE)], axis=-1)


class ScheduledRho:
    """The scheduled rho (module docstring) with parameters ``theta``, with stable-baselines3's ``predict``.

    Args:
        theta: the law's :data:`N_PARAMETERS` numbers, a ``(2, 6)`` matrix or flat in its row order (the
            ``rho_A`` row first).
        phase_reference: ``"command"`` or ``"estimate"`` (the environment's, in ``env_kwargs``).
        amplitude_reference: the environment's, as :class:`baselines.FixedOffsets` takes it.
        max_rho_a: the environment's bound on ``rho_A`` at action +-1 (rad).
        max_rho_phi: the same for ``rho_phi`` (rad).
        control_dt: the environment's control period (s).

    Raises:
        ValueError: ``theta`` of another size or not finite, a bound or period out of range, or an unknown
            reference.
    """

    def __init__(self, theta, *, phase_reference: str = "command", amplitude_reference: str = "estimate",
                 max_rho_a: float = DEFAULT_MAX_RHO_A, max_rho_phi: float = DEFAULT_MAX_RHO_PHI,
                 control_dt: float = CONTROL_DT_S):
        check_references(phase_reference, amplitude_reference)
        max_rho_a = real_arg("max_rho_a", max_rho_a, lambda v: 0 < v <= 1.0, "in (0, 1] rad")
        max_rho_phi = real_arg("max_rho_phi", max_rho_phi, lambda v: 0 < v <= np.pi, "in (0, pi] rad")
        control_dt = real_arg("control_dt", control_dt, lambda v: v > 0, "a positive period (s)")
        theta = np.array(theta, dtype=float)
        if theta.size != N_PARAMETERS or not np.all(np.isfinite(theta)):
            raise ValueError(f"theta must be {N_PARAMETERS} finite numbers ({len(OFFSETS)} x {len(FEATURES)}), "
                             f"got shape {theta.shape}")
        #: The law's parameters, ``(2, 6)``: row ``k`` maps the features to offset ``k``'s tanh argument.
        self.theta = theta.reshape(len(OFFSETS), len(FEATURES))
        #: The bounds (rad) that an action of +-1 means.
        self.max_offsets = np.array([max_rho_a, max_rho_phi])
        #: The environment arguments this policy is meant for: ``gym.make(task_id, **policy.env_kwargs)``.
        self.env_kwargs = {"phase_reference": phase_reference, "amplitude_reference": amplitude_reference,
                           "max_rho_a": max_rho_a, "max_rho_phi": max_rho_phi, "control_dt": control_dt}

    @classmethod
    def constant(cls, rho_a: float, rho_phi: float, **kwargs) -> ScheduledRho:
        """The law that is the fixed rho ``(rho_a, rho_phi)`` (rad; within the bounds, not at them): only the
        constant feature's weights, ``atanh(rho / max_rho)``; ``kwargs`` as the class takes them.  A fit starts
        from the best single fixed rho this way."""
        law = cls(np.zeros(N_PARAMETERS), **kwargs)
        for k, rho in enumerate((rho_a, rho_phi)):
            ratio = real_arg(OFFSETS[k], rho, lambda v, m=law.max_offsets[k]: abs(v) < m,
                             f"strictly within +-{law.max_offsets[k]} rad") / law.max_offsets[k]
            law.theta[k, 0] = math.atanh(ratio)
        return law

    def action(self, observation) -> np.ndarray:
        """The normalised action (in (-1, 1)) for an observation ``(18,)`` or a batch ``(n, 18)``, float32."""
        return np.tanh(features(observation) @ self.theta.T).astype(np.float32)

    def offsets(self, observation) -> np.ndarray:
        """``(rho_A, rho_phi)`` (rad) for an observation ``(18,)`` (or ``(n, 2)`` for a batch)."""
        return np.tanh(features(observation) @ self.theta.T) * self.max_offsets

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False):
        """``(action, state)`` as stable-baselines3 returns them, for an observation ``(18,)`` or ``(n_envs,
        18)``; ``state`` is passed through (the law has none)."""
        return self.action(observation), state

    def record(self) -> dict:
        """The law as JSON: ``theta`` by offset and feature, and ``env_kwargs`` (:meth:`from_record` reads it)."""
        return {"theta": {o: dict(zip(FEATURES, map(float, row))) for o, row in zip(OFFSETS, self.theta)},
                "env_kwargs": dict(self.env_kwargs)}

    @classmethod
    def from_record(cls, record: dict) -> ScheduledRho:
        """The law of :meth:`record`'s output.

        Raises:
            ValueError: an offset or feature missing or unknown.
        """
        theta = record["theta"]
        if set(theta) != set(OFFSETS) or any(set(row) != set(FEATURES) for row in theta.values()):
            raise ValueError(f"a scheduled rho's theta needs the offsets {OFFSETS} with the features {FEATURES}")
        return cls([[theta[o][f] for f in FEATURES] for o in OFFSETS], **record.get("env_kwargs", {}))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.env_kwargs.items())
        return f"{type(self).__name__}({np.round(self.theta, 6).tolist()!r}, {args})"


def schedule_figure(law: ScheduledRho, path, *, a_dot=(-0.04, -0.02, 0.0, 0.02, 0.04)) -> None:
    """The law drawn: its ``rho_A`` and ``rho_phi`` (rad) against ``A_est`` over the measured range, one line
    per ``A_dot_est`` of ``a_dot`` (rad/s), round a pole (``nu_est`` 0.28, rolling at 0.9 rad/s) and inside a
    pipe (``nu_est`` 0.2, at -0.9 rad/s); saved to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex="col", constrained_layout=True)
    for col, (where, wall, nu, roll, span) in enumerate((("round a pole", 0.0, 0.28, 0.9, (0.9, 1.45)),
                                                         ("inside a pipe", 1.0, 0.2, -0.9, (0.8, 1.15)))):
        amplitude = np.linspace(*span, 60)
        for rate in a_dot:
            obs = np.zeros((amplitude.size, len(OBSERVATION_ELEMENTS)))
            obs[:, _INDEX["A_est"]], obs[:, _INDEX["nu_est"]] = amplitude, nu
            obs[:, _INDEX["phi_dot_est"]], obs[:, _INDEX["A_dot_est"]] = roll, rate
            obs[:, WALL_INDEX] = wall
            rho = law.offsets(obs)
            for row in range(2):
                axes[row, col].plot(amplitude, rho[:, row], label=f"A_dot_est {rate:+.2f} rad/s")
        axes[0, col].set_title(where)
        axes[1, col].set_xlabel("A_est (rad)")
    for row, name in enumerate(("rho_A (rad)", f"rho_phi (rad; {law.env_kwargs['phase_reference']} reference)")):
        axes[row, 0].set_ylabel(name)
    axes[0, 1].legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
