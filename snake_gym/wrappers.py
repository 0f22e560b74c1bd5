"""Gymnasium wrappers for learning on the gait-offset interface.

:class:`ResidualAction` makes the agent's action a *correction* to a fixed-offset baseline: the environment
receives ``clip(base + scale * agent_action, -1, 1)``, where ``base`` is the baseline's normalised action.  An
agent that outputs zeros is the baseline, so learning starts from a controller that already climbs and holds
(with PPO's initial action noise, a free policy falls for tens of thousands of steps on PoleHeld first).  It
can be named in an rl-zoo3 YAML file::

    env_wrapper:
      - snake_gym.wrappers.ResidualAction:
          baseline: IV-B position compliance
          scale: 0.5

The baseline's environment arguments (its phase and amplitude references) must be the environment's: the
wrapper checks them and says which to pass to ``gym.make``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from snake_gym.envs.arguments import real_arg


def baseline_policy(baseline, env_id: str | None = None):
    """A fixed-offset baseline from a name (:func:`baselines.resolve_baseline`: one of the paper's three, or
    ``"best fixed rho"`` or ``"most successful fixed rho"``, the tuned ones for ``env_id``), a dict of
    :class:`baselines.FixedOffsets` arguments, or a policy.

    Raises:
        ValueError: an unknown name, or a tuned baseline without a task the tuning covered.
    """
    from baselines import FixedOffsets, resolve_baseline

    if isinstance(baseline, dict):
        return FixedOffsets(**baseline)
    if isinstance(baseline, str):
        return resolve_baseline(baseline, env_id)
    if hasattr(baseline, "action"):
        return baseline
    raise ValueError(f"baseline must be a name, a dict of FixedOffsets arguments or a FixedOffsets, got {baseline!r}")


def residual_action(base: np.ndarray, agent_action, scale: float) -> np.ndarray:
    """``clip(base + scale * agent_action, -1, 1)`` as float32, for one action or a batch."""
    a = np.asarray(agent_action, dtype=np.float32)
    return np.clip(base + np.float32(scale) * a, -1.0, 1.0).astype(np.float32)


class ResidualAction(gym.ActionWrapper):
    """The agent's action, scaled by ``scale``, added to a fixed-offset baseline's (module docstring).

    Args:
        env: a snake_gym environment made with the baseline's ``env_kwargs`` (its references and bounds).
        baseline: see :func:`baseline_policy` (default: the paper's IV-B).
        scale: how far the agent may move the action from the baseline's, as a fraction of the action range
            (in (0, 2]; 2 reaches every action from any baseline).

    Attributes:
        base: the baseline's normalised action, float32 ``(2,)``.
    """

    def __init__(self, env: gym.Env, baseline="IV-B position compliance", scale: float = 0.5):
        super().__init__(env)
        spec = env.spec
        self.baseline = baseline_policy(baseline, spec.id if spec is not None else None)
        self.scale = real_arg("scale", scale, lambda v: 0 < v <= 2, "in (0, 2]")
        u = env.unwrapped
        for key, value in self.baseline.env_kwargs.items():
            if getattr(u, key) != value:
                raise ValueError(f"the baseline {self.baseline!r} needs {key}={value!r} but the environment has "
                                 f"{getattr(u, key)!r}: make it with gym.make(..., **baseline.env_kwargs)")
        if not isinstance(getattr(self.baseline, "action", None), np.ndarray):
            raise ValueError(f"the baseline {self.baseline!r} has no constant action to add a residual to (the "
                             "scheduled rho's offsets change with the observation): a residual's base is a fixed "
                             "offset or one of the paper's controllers")
        self.base = self.baseline.action.astype(np.float32)

    def action(self, action):
        return residual_action(self.base, action, self.scale)
