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

The base may also be a law of the observation, the scheduled rho (``baseline: scheduled rho``, the shipped
law, :func:`baselines.scheduled_rho`): ``base`` is then the law's action for the observation the agent acted
on (the environment's :attr:`~snake_gym.envs.snake_pole_env.SnakePoleEnv.last_observation`), so an agent
that outputs zeros is the scheduled rho, episode for episode.  The wrapper still only maps the action (its
``step`` is ``ActionWrapper``'s), so a vector environment's worlds still step in parts.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from snake_gym.envs.arguments import real_arg


def baseline_policy(baseline, env_id: str | None = None):
    """A fixed-offset baseline from a name (:func:`baselines.resolve_baseline`: one of the paper's three, or
    ``"best fixed rho"`` or ``"most successful fixed rho"``, the tuned ones for ``env_id``, or ``"scheduled
    rho"``), a dict of :class:`baselines.FixedOffsets` arguments (or, with a ``"theta"``, a scheduled rho's:
    its ``record()["theta"]`` and its environment arguments), or a policy.

    Raises:
        ValueError: an unknown name, or a tuned baseline without a task the tuning covered.
    """
    from baselines import FixedOffsets, resolve_baseline

    if isinstance(baseline, dict) and "theta" in baseline:
        from baselines.scheduled import ScheduledRho

        return ScheduledRho.from_record({"theta": baseline["theta"],
                                         "env_kwargs": {k: v for k, v in baseline.items() if k != "theta"}})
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
    """The agent's action, scaled by ``scale``, added to a fixed-offset baseline's, or to a law's for the
    observation the agent acted on (module docstring).

    Args:
        env: a snake_gym environment made with the baseline's ``env_kwargs`` (its references and bounds).
        baseline: see :func:`baseline_policy` (default: the paper's IV-B).
        scale: how far the agent may move the action from the baseline's, as a fraction of the action range
            (in (0, 2]; 2 reaches every action from any baseline).

    Attributes:
        base: the baseline's normalised action, float32 ``(2,)``; None for a law (its action changes with the
            observation).

    Raises:
        ValueError: the baseline's environment arguments are not the environment's; a baseline with neither a
            constant action nor a law of the observation; a law on an environment that keeps no observation.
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
        constant = getattr(self.baseline, "action", None)
        if isinstance(constant, np.ndarray):
            self.base = constant.astype(np.float32)
        elif callable(constant):  # a law of the observation: the scheduled rho
            if not hasattr(u, "last_observation"):
                raise ValueError(f"the baseline {self.baseline!r} is a law of the observation, and "
                                 f"{type(u).__name__} keeps no last_observation for it to read")
            self.base = None
        else:
            raise ValueError(f"the baseline {self.baseline!r} has neither a constant action nor a law of the "
                             "observation (action(observation)) to add a residual to")

    def action(self, action):
        base = self.base if self.base is not None else self.baseline.action(self.unwrapped.last_observation)
        return residual_action(base, action, self.scale)
