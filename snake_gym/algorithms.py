"""The learning algorithms snake_gym trains, saves and loads, in one place, by rl-zoo3's names.

========== ====================================== ==========================================
name       class                                  kind
========== ====================================== ==========================================
a2c        ``stable_baselines3.A2C``              on-policy
ddpg       ``stable_baselines3.DDPG``             off-policy
ppo        ``stable_baselines3.PPO``              on-policy
sac        ``stable_baselines3.SAC``              off-policy (automatic entropy)
td3        ``stable_baselines3.TD3``              off-policy
ppo_lstm   ``sb3_contrib.RecurrentPPO``           on-policy, recurrent (an LSTM's state per world)
tqc        ``sb3_contrib.TQC``                    off-policy (SAC's entropy, truncated quantile critics)
========== ====================================== ==========================================

The names are rl-zoo3's (``python -m rl_zoo3.train --algo ppo_lstm``), and so are the hyperparameter files'
(``snake_gym/hyperparams/<name>.yml``).  A run's ``metadata.json`` records both: ``"algo"`` (the name) and
``"algorithm"`` (the class's name, which :class:`snake_gym.learned.LearnedPolicy` loads by; runs saved before
``"algo"`` was recorded give only the class's name, ``"PPO"``).
"""

from __future__ import annotations

import importlib

#: rl-zoo3's name -> (module, class name).
ALGORITHMS: dict[str, tuple[str, str]] = {
    "a2c": ("stable_baselines3", "A2C"),
    "ddpg": ("stable_baselines3", "DDPG"),
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "td3": ("stable_baselines3", "TD3"),
    "ppo_lstm": ("sb3_contrib", "RecurrentPPO"),
    "tqc": ("sb3_contrib", "TQC"),
}
#: The names, in :data:`ALGORITHMS`' order.
ALGOS = tuple(ALGORITHMS)
#: Those whose policy carries a state from step to step (an evaluation passes it back with the episode starts).
RECURRENT = frozenset({"ppo_lstm"})
_BY_CLASS = {cls: name for name, (_, cls) in ALGORITHMS.items()}


def algo_name(name: str) -> str:
    """rl-zoo3's name of an algorithm given by that name (``"ppo_lstm"``) or by its class's (``"RecurrentPPO"``,
    as ``metadata.json``'s ``"algorithm"`` records it; ``"PPO"``).

    Raises:
        ValueError: neither (the message lists the names).
    """
    if name in ALGORITHMS:
        return name
    if name in _BY_CLASS:
        return _BY_CLASS[name]
    raise ValueError(f"unknown algorithm {name!r}: one of {ALGOS} (or their classes, "
                     f"{tuple(_BY_CLASS)})")


def algorithm_class(name: str) -> type:
    """The class of the algorithm ``name`` (:func:`algo_name`'s forms), imported here (sb3-contrib's on demand)."""
    module, cls = ALGORITHMS[algo_name(name)]
    return getattr(importlib.import_module(module), cls)


def class_name(name: str) -> str:
    """The class's name of the algorithm ``name`` (``"ppo_lstm"`` -> ``"RecurrentPPO"``)."""
    return ALGORITHMS[algo_name(name)][1]


def is_recurrent(name: str) -> bool:
    """Whether the algorithm ``name``'s policy carries a state from step to step (:data:`RECURRENT`)."""
    return algo_name(name) in RECURRENT


__all__ = ["ALGORITHMS", "ALGOS", "RECURRENT", "algo_name", "algorithm_class", "class_name", "is_recurrent"]
