"""rl-zoo3's hyperparameter format, read as rl-zoo3 2.9.2 reads it (``rl_zoo3/exp_manager.py``), in one place:
:mod:`snake_gym.training` and the sweeps train from it.

An entry (keyed by environment id) holds the run's settings and the algorithm's own arguments.  Every key
rl-zoo3 knows is either honoured as rl-zoo3 honours it or refused with a :class:`ZooKeyError` that names it,
and a key that is neither rl-zoo3's nor an argument of the algorithm is refused the same way, before anything
is built (rl-zoo3 would hand it to the algorithm, which raises a ``TypeError`` mid-setup):

==================== =====================================================================================
key                  what it does here (as in rl-zoo3)
==================== =====================================================================================
``n_timesteps``      the steps of the run (a command line's ``--steps`` overrides it)
``policy``           the policy: a name (``MlpPolicy``, ``MlpLstmPolicy``) or a dotted class name;
                     RecurrentPPO's ``MlpLstmPolicy`` is :class:`snake_gym.recurrent.SequenceLstmPolicy`,
                     the same policy with its training sequences through the LSTM in one call (faster)
``n_envs``           the worlds trained on at once
``normalize``        ``true``, or the keyword arguments of ``VecNormalize`` as a dict or its text
                     (``"dict(norm_obs=True, norm_reward=False)"``); ``gamma`` is the algorithm's
``env_kwargs``       the environment's arguments
``env_wrapper``      a Gymnasium wrapper around each world: a dotted name, or a list of names and
                     ``{name: kwargs}``
``vec_env_wrapper``  the same, of ``VecEnvWrapper`` classes around the vector env (inside ``VecNormalize``)
``frame_stack``      ``VecFrameStack(n_stack)`` outside ``VecNormalize`` (the normalised frames are stacked);
                     :class:`snake_gym.learned.LearnedPolicy` stacks them the same way when it evaluates
``callback``         callbacks added to the run's own: the same format as ``env_wrapper``
``policy_kwargs``    the policy's arguments, a dict or its text (``nn.ReLU``-style activations allowed)
``learning_rate``,   ``lin_<value>``: a linear decay from ``value`` to 0 (rl-zoo3's ``SimpleLinearSchedule``)
``clip_range``,
``clip_range_vf``,
``delta_std``
``train_freq``       a list becomes a tuple (``[1, "episode"]``)
``noise_type``,      an off-policy algorithm's action noise, ``normal`` or ``ornstein-uhlenbeck`` with
``noise_std``        standard deviation ``noise_std`` (in the action's units, -1..1); both or neither, and
                     only for an algorithm that takes ``action_noise``
``replay_buffer_     the replay buffer's arguments (a dict or its text)
kwargs``
``monitor_kwargs``   refused: the worlds' episode statistics are kept by :class:`snake_gym.sb3.ThreadVecEnv`,
                     not by a ``Monitor`` writing files
``replay_buffer_     refused: the tasks are not goal-conditioned (HER's buffer has nothing to relabel)
class``
==================== =====================================================================================

Keys starting with ``_`` are snake_gym's own bookkeeping (never the YAML's).  ``normalize_kwargs`` is not a key
of rl-zoo3's format (rl-zoo3 fills it from ``normalize``): it is refused, with that said.
"""

from __future__ import annotations

import ast
import importlib
import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

#: Keys of an entry that are the run's, not the algorithm's arguments (honoured as the module docstring says).
ZOO_KEYS = ("n_timesteps", "policy", "n_envs", "normalize", "env_kwargs", "env_wrapper", "vec_env_wrapper",
            "frame_stack", "callback", "policy_kwargs", "noise_type", "noise_std")
#: Keys rl-zoo3 knows that are refused here, with why.
REFUSED_KEYS = {
    "monitor_kwargs": "the worlds' episode statistics are kept by snake_gym.sb3.ThreadVecEnv, not by a Monitor "
                      "writing files",
    "replay_buffer_class": "the tasks are not goal-conditioned: HER's replay buffer has nothing to relabel",
    "normalize_kwargs": "it is not a key of rl-zoo3's format: give VecNormalize's arguments as normalize, e.g. "
                        "normalize: \"dict(norm_obs=True, norm_reward=False)\"",
}
#: Arguments rl-zoo3 turns from ``lin_<value>`` into a linear schedule.
SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf", "delta_std")


class TrainingError(ValueError):
    """A training that cannot be run as asked (a missing hyperparameter entry or checkpoint, a refused key); the
    command lines turn it into an exit with its message (:mod:`snake_gym.training` has it too)."""


class ZooKeyError(TrainingError):
    """A key of a hyperparameter entry that is refused, or that neither rl-zoo3 nor the algorithm knows."""


def _torch_attribute(node: ast.Attribute):
    """``nn.ReLU`` or ``th.nn.Tanh`` (``torch.nn.ELU``): an attribute of torch, as rl-zoo3's files name them."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name) or node.id not in ("nn", "th", "torch"):
        raise ValueError(f"only attributes of torch (nn.X, th.nn.X) may be named, not {ast.unparse(node)}...")
    import torch

    value = torch.nn if node.id == "nn" else torch
    for part in reversed(parts):
        value = getattr(value, part)
    return value


def literal_call(text: str):
    """``dict(a=1, b=[2, 3])`` or a literal, as rl-zoo3 writes ``policy_kwargs`` and ``normalize``, evaluated
    without ``eval``: only ``dict(...)`` calls, literals, lists and dicts of them, and torch's attributes
    (``nn.ReLU``)."""
    node = ast.parse(text, mode="eval").body

    def value(n):
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "dict" and not n.args:
            return {kw.arg: value(kw.value) for kw in n.keywords}
        if isinstance(n, ast.Attribute):
            return _torch_attribute(n)
        if isinstance(n, ast.List):
            return [value(e) for e in n.elts]
        if isinstance(n, ast.Dict) and None not in n.keys:
            return {ast.literal_eval(k): value(v) for k, v in zip(n.keys, n.values)}
        return ast.literal_eval(n)

    return value(node)


def load_hyperparams(path: Path, env_id: str) -> dict:
    """The entry for ``env_id`` of an rl-zoo3 YAML file, with string ``policy_kwargs``, ``normalize`` and
    ``replay_buffer_kwargs`` parsed where they hold literals only (one that names a torch class, ``nn.ReLU``,
    stays text, so that the entry stays JSON for the run's metadata and the sweeps' trials, and
    :func:`run_settings` parses it).

    Raises:
        TrainingError: the file has no entry for ``env_id`` (the message lists those it has).
    """
    conf = yaml.safe_load(Path(path).read_text())
    if env_id not in conf:
        raise TrainingError(f"{path} has no entry for {env_id}; it has {sorted(conf)}")
    hp = dict(conf[env_id])
    for key in ("policy_kwargs", "normalize", "replay_buffer_kwargs"):
        if isinstance(hp.get(key), str) and not _names_torch(hp[key]):
            hp[key] = literal_call(hp[key])
    return hp


def _names_torch(text: str) -> bool:
    return any(isinstance(n, ast.Attribute) for n in ast.walk(ast.parse(text, mode="eval")))


def literal_or_word(text: str):
    """A command-line value: a Python literal (``2.0``, ``[1, 2]``, ``True``), or else the text itself (a bare
    word such as ``estimate``)."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def linear_schedule(initial: float):
    """rl-zoo3's ``lin_<initial>``: a schedule from ``initial`` at the start down to 0 at the end of training
    (SB3's ``progress_remaining`` times ``initial``)."""
    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def named_entries(spec) -> list[tuple[str, dict]]:
    """rl-zoo3's list format (a dotted name, or a list of names and ``{name: kwargs}``; empty: none) as
    ``(dotted name, kwargs)`` pairs."""
    if not spec:
        return []
    out = []
    for entry in spec if isinstance(spec, list) else [spec]:
        name, kwargs = (entry, {}) if isinstance(entry, str) else next(iter(entry.items()))
        out.append((name, kwargs or {}))
    return out


def _classes(spec) -> list[tuple[type, dict]]:
    """:func:`named_entries` with each name imported: ``(class, kwargs)``."""
    out = []
    for name, kwargs in named_entries(spec):
        module, cls = name.rsplit(".", 1)
        out.append((getattr(importlib.import_module(module), cls), kwargs))
    return out


def wrapper_class(env_wrapper) -> Callable | None:
    """A function ``env -> wrapped env`` from rl-zoo3's ``env_wrapper`` (or ``vec_env_wrapper``) format, or None."""
    if not env_wrapper:
        return None
    wrappers = _classes(env_wrapper)

    def wrap(env):
        for cls, kwargs in wrappers:
            env = cls(env, **kwargs)
        return env

    return wrap


@dataclass
class RunSettings:
    """An entry split as rl-zoo3 splits it (:func:`run_settings`): the algorithm's keyword arguments, and what
    the run builds around it."""

    algo_kwargs: dict
    policy: Any = "MlpPolicy"
    policy_kwargs: dict | None = None
    normalize: dict | None = None  #: VecNormalize's keyword arguments (gamma set), or None
    frame_stack: int | None = None
    env_wrapper: Callable | None = None
    vec_env_wrapper: Callable | None = None
    callbacks: list = field(default_factory=list)  #: (class, kwargs) pairs, made per run


#: Arguments of the algorithms that the run sets itself, never an entry.
RUN_ARGUMENTS = {"seed": "the run's --seed", "device": "the run's --device", "verbose": "the run (0)",
                 "env": "the run's environments", "policy_kwargs": None, "policy": None}


def run_settings(hp: dict, algo_cls: type, n_actions: int = 2) -> RunSettings:
    """Split the entry ``hp`` for the algorithm ``algo_cls`` as rl-zoo3 does (the module docstring's table);
    ``n_actions``: the action's size, for the action noise (the gait offsets': 2).

    Raises:
        ZooKeyError: a refused key, one the run sets itself (``seed``, ``device``, ``verbose``), the action
            noise for an algorithm that takes none or half of it, or a key that is neither rl-zoo3's nor an
            argument of ``algo_cls`` (all such keys are named, with the algorithm's arguments).
        ValueError: a bad value (``frame_stack`` not a positive integer, an unknown ``noise_type``).
    """
    refused = [k for k in hp if k in REFUSED_KEYS]
    if refused:
        raise ZooKeyError("; ".join(f"hyperparameter {k!r} is refused: {REFUSED_KEYS[k]}" for k in refused))
    own = [k for k in hp if RUN_ARGUMENTS.get(k)]
    if own:
        raise ZooKeyError("; ".join(f"hyperparameter {k!r} is set by {RUN_ARGUMENTS[k]}, not by the entry"
                                    for k in own))
    parameters = inspect.signature(algo_cls.__init__).parameters
    taken = set(parameters) - {"self", *RUN_ARGUMENTS}
    if ("noise_type" in hp or "noise_std" in hp) and "action_noise" not in taken:
        raise ZooKeyError(f"noise_type and noise_std are an off-policy learner's action noise; {algo_cls.__name__} "
                          "takes none")
    if ("noise_type" in hp) != ("noise_std" in hp):
        raise ZooKeyError("noise_type and noise_std go together (rl-zoo3 reads both)")
    unknown = [k for k in hp if not k.startswith("_") and k not in ZOO_KEYS and k not in taken]
    if unknown:
        raise ZooKeyError(f"hyperparameters {unknown} are neither rl-zoo3's keys nor arguments of "
                          f"{algo_cls.__name__} (its arguments: {sorted(taken)})")
    kwargs = {k: v for k, v in hp.items() if k not in ZOO_KEYS and not k.startswith("_")}
    for key in SCHEDULED:
        if isinstance(kwargs.get(key), str):
            kind, _, initial = kwargs[key].partition("_")
            if kind != "lin":
                raise ValueError(f"{key}: only linear schedules (lin_<value>) are rl-zoo3's, got {kwargs[key]!r}")
            kwargs[key] = linear_schedule(float(initial))
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    if isinstance(kwargs.get("replay_buffer_kwargs"), str):
        kwargs["replay_buffer_kwargs"] = literal_call(kwargs["replay_buffer_kwargs"])
    if hp.get("noise_type") is not None:
        noise = str(hp["noise_type"]).strip()
        if noise not in ("normal", "ornstein-uhlenbeck"):
            raise ValueError(f"noise_type must be 'normal' or 'ornstein-uhlenbeck', got {noise!r}")
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        sigma = float(hp["noise_std"]) * np.ones(n_actions)
        cls = NormalActionNoise if noise == "normal" else OrnsteinUhlenbeckActionNoise
        kwargs["action_noise"] = cls(mean=np.zeros(n_actions), sigma=sigma)
    policy = hp.get("policy", "MlpPolicy")
    if isinstance(policy, str) and "." in policy:
        module, name = policy.rsplit(".", 1)
        policy = getattr(importlib.import_module(module), name)
    elif policy == "MlpLstmPolicy":  # a name only sb3-contrib's recurrent algorithms know
        from sb3_contrib import RecurrentPPO

        if issubclass(algo_cls, RecurrentPPO):  # the same policy, its LSTMs over whole sequences
            from snake_gym.recurrent import SequenceLstmPolicy

            policy = SequenceLstmPolicy
    policy_kwargs = hp.get("policy_kwargs")
    if isinstance(policy_kwargs, str):
        policy_kwargs = literal_call(policy_kwargs)
    normalize = hp.get("normalize", False)
    if isinstance(normalize, str):
        normalize = literal_call(normalize)
    if normalize:
        normalize = dict(normalize) if isinstance(normalize, dict) else {}
        if "gamma" in hp:
            normalize["gamma"] = hp["gamma"]
    else:
        normalize = None
    stack = hp.get("frame_stack")
    if stack is not None and (isinstance(stack, bool) or not isinstance(stack, int) or stack < 1):
        raise ValueError(f"frame_stack must be a positive integer, got {stack!r}")
    return RunSettings(algo_kwargs=kwargs, policy=policy, policy_kwargs=policy_kwargs, normalize=normalize,
                       frame_stack=stack if stack and stack > 1 else None,
                       env_wrapper=wrapper_class(hp.get("env_wrapper")),
                       vec_env_wrapper=wrapper_class(hp.get("vec_env_wrapper")),
                       callbacks=_classes(hp["callback"]) if hp.get("callback") else [])


__all__ = ["REFUSED_KEYS", "RUN_ARGUMENTS", "RunSettings", "SCHEDULED", "TrainingError", "ZOO_KEYS", "ZooKeyError", "linear_schedule", "literal_call",
           "literal_or_word", "load_hyperparams", "named_entries", "run_settings", "wrapper_class"]
