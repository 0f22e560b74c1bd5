"""Learned offset policies saved on disk, loaded as policies the evaluation runs like any baseline.

A saved policy is a folder (by default under the project's ``models/``) holding:

* ``model.zip``: a stable-baselines3 model (``model.save(...)``), trained on the gait-offset interface;
* ``metadata.json``: at least ``{"algorithm": "PPO", "env_id": "SnakeGym/PoleClimb-v2"}`` (the algorithm by its
  class's name or rl-zoo3's, :mod:`snake_gym.algorithms`: ``"RecurrentPPO"``, ``"TQC"``...); optionally
  ``"env_kwargs"`` (the arguments it was trained with), ``"residual"`` (``{"baseline": FixedOffsets
  arguments, or a scheduled rho's ``theta`` and environment arguments, "scale": s}``: the model's action is a
  correction to that baseline's, :class:`snake_gym.wrappers.ResidualAction`), and whatever the training
  recorded (seeds, steps, command, commit); ``scripts/train.py`` writes it;
* optionally ``vecnormalize.pkl``: the VecNormalize statistics the model's observations were normalised with;
* optionally ``learning_curve.csv`` (columns ``timesteps,mean_return``), which the evaluation plots.

:class:`LearnedPolicy` answers ``predict`` like the model and carries in ``env_kwargs`` the *interface*
arguments it was trained with (:data:`INTERFACE_KWARGS`: the references and offset bounds that fix what an
action means), so that it runs on any task; the task's own arguments are the task's.

**Memory.**  A policy with memory, a recurrent model (``ppo_lstm``) or one trained on stacked frames (the
hyperparameters' ``frame_stack``, rl-zoo3's ``VecFrameStack`` outside ``VecNormalize``), carries it in the
``state`` that ``predict`` returns: pass it back at the next step, with ``episode_start`` True at an episode's
first step, as stable-baselines3's own evaluation does (:func:`snake_gym.evaluation.run_episode` does).  The
frames are stacked as ``VecFrameStack`` stacks them: at an episode's start zeros with the first normalised
observation last, then each step the oldest dropped and the newest appended.
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path

import numpy as np

#: Vector-env wrappers a model may have been trained inside and still be evaluated without: they change the
#: training's rewards or only check it, never an observation or an action.
REWARD_ONLY_VEC_WRAPPERS = frozenset({"snake_gym.sb3.VecPotentialShaping",
                                      "stable_baselines3.common.vec_env.VecCheckNan"})
#: Environment arguments that fix what an action and an observation mean; a learned policy keeps them on every
#: task it is evaluated on.
INTERFACE_KWARGS = ("phase_reference", "amplitude_reference", "max_rho_a", "max_rho_phi", "control_dt")


def current_env_id(env_id: str) -> str:
    """The registered id of the task ``env_id`` names at an earlier version (as a model trained before a bump
    records it): ``SnakeGym/PoleClimb-v0`` and ``-v1`` become ``SnakeGym/PoleClimb-v2``, ``PipeClimb-v0``
    ``PipeClimb-v1``, ``PoleFamily-v0`` ``PoleFamily-v1``; an id of no registered task is returned as it is.

    The bumps a saved policy crosses this way leave what it does unchanged: v0 -> v1 of the pole tasks changed
    the success criterion and the reward only, and the pole v2 / pipe v1 bump added the wall element at the
    end of the observation, which :class:`LearnedPolicy` leaves out for a model trained before it.  The family's
    v1 draws other contexts in ``train``; a policy trained on v0 is evaluated on v1's contexts as on any other.
    """
    import snake_gym

    namespace, _, name = env_id.rpartition("/")
    task, _, version = name.rpartition("-")
    if not (task and version.startswith("v") and version[1:].isdigit()):
        return env_id
    for current in snake_gym.ENV_IDS:
        c_namespace, _, c_name = current.rpartition("/")
        c_task, _, c_version = c_name.rpartition("-")
        if c_namespace == namespace and c_task == task and int(version[1:]) <= int(c_version[1:]):
            return current
    return env_id


class LearnedPolicy:
    """A saved stable-baselines3 model with its metadata (module docstring).

    Attributes:
        name: the folder's name; folder: where it was loaded from; metadata: its ``metadata.json``.
        env_kwargs: the interface arguments it was trained with (:data:`INTERFACE_KWARGS`).
        model: the stable-baselines3 model (on the CPU).
        observation_size: how many observation elements the model takes: 18, or 17 for a model trained before
            the wall element (:data:`~snake_gym.envs.outputs.PRE_WALL_ELEMENTS`), which is fed the first 17 of
            every observation (the same elements in the same places) and so acts as it did when trained.
        trained_layout: ``"current"``, or ``"pre-wall"`` for such a model.
    """

    def __init__(self, folder):
        folder = Path(folder)
        meta_path, model_path = folder / "metadata.json", folder / "model.zip"
        if not meta_path.is_file() or not model_path.is_file():
            raise FileNotFoundError(f"{folder} must hold metadata.json and model.zip")
        self.metadata = json.loads(meta_path.read_text())
        from snake_gym.algorithms import algo_name, algorithm_class, is_recurrent

        algorithm = self.metadata.get("algorithm")
        try:
            self.algo = algo_name(str(algorithm))
        except ValueError as err:
            raise ValueError(f"{meta_path}: {err}") from None
        self.model = algorithm_class(self.algo).load(str(model_path), device="cpu")
        self.recurrent = is_recurrent(self.algo)
        hyperparams = self.metadata.get("hyperparams") or {}
        from snake_gym.zoo import named_entries

        changed = [n for n, _ in named_entries(hyperparams.get("vec_env_wrapper"))
                   if n not in REWARD_ONLY_VEC_WRAPPERS]
        if changed:  # the evaluation steps one environment, without them: only those that leave actions alone
            raise ValueError(f"{meta_path}: trained inside vec_env_wrapper {changed}, which the evaluation cannot "
                             f"apply; only {sorted(REWARD_ONLY_VEC_WRAPPERS)} (they change the training's rewards "
                             "or check it, not what the policy sees or does) are evaluated without them")
        stack = hyperparams.get("frame_stack")
        self.frame_stack = int(stack) if stack and int(stack) > 1 else None
        self.name, self.folder = folder.name, folder
        from snake_gym.envs.outputs import OBSERVATION_ELEMENTS, PRE_WALL_ELEMENTS

        self.observation_size = int(self.model.observation_space.shape[-1]) // (self.frame_stack or 1)
        if self.observation_size not in (len(OBSERVATION_ELEMENTS), PRE_WALL_ELEMENTS):
            raise ValueError(f"{model_path}: the model takes {self.observation_size} observation elements; the "
                             f"environments give {len(OBSERVATION_ELEMENTS)} (or the first {PRE_WALL_ELEMENTS}, "
                             "before the wall element)")
        self.trained_layout = "current" if self.observation_size == len(OBSERVATION_ELEMENTS) else "pre-wall"
        trained = dict(self.metadata.get("env_kwargs") or {})
        self.env_kwargs = {k: trained[k] for k in INTERFACE_KWARGS if k in trained}
        self.obs_normalizer = None
        stats = folder / "vecnormalize.pkl"
        if stats.is_file():
            import pickle

            with open(stats, "rb") as f:
                self.obs_normalizer = pickle.load(f)  # a VecNormalize without its env: its statistics
        self.residual = self.metadata.get("residual")
        if self.residual is not None:
            from snake_gym.wrappers import baseline_policy

            base = baseline_policy(dict(self.residual["baseline"]))
            # a fixed offset's action, or a law of the observation (the scheduled rho's, kept in the metadata)
            self._base_action = base.action.astype(np.float32) if isinstance(base.action, np.ndarray) else None
            self._base_law = base if self._base_action is None else None
            self.env_kwargs = {**self.env_kwargs, **base.env_kwargs}

    @property
    def has_memory(self) -> bool:
        """Whether ``predict``'s ``state`` carries something from step to step (module docstring)."""
        return self.recurrent or self.frame_stack is not None

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False):
        """stable-baselines3's ``predict``, for a single or a batched observation: the observation cut to the
        elements the model was trained on (:attr:`observation_size`), normalised with the saved statistics,
        stacked with the earlier frames (``frame_stack``), and a residual model's action added to its baseline's.
        ``state``: what the last call returned (None at the first step); ``episode_start``: per observation,
        whether it is an episode's first (None: only where ``state`` is None)."""
        obs = np.asarray(observation, dtype=np.float64)
        raw = obs  # a law's residual adds to the law's action for the observation as the environment gave it
        if obs.shape[-1] > self.observation_size:  # a model trained before the wall element: its 17 elements
            obs = obs[..., :self.observation_size]
        if self.obs_normalizer is not None and self.obs_normalizer.norm_obs:
            obs = self.obs_normalizer.normalize_obs(obs)
        frames = None
        if self.frame_stack is not None:
            frames, state = state if state is not None else (None, None)
            frames = self._stacked(obs, frames, episode_start)
            obs = frames
        action, state = self.model.predict(obs, state=state, episode_start=episode_start,
                                           deterministic=deterministic)
        if self.residual is not None:
            from snake_gym.wrappers import residual_action

            base = self._base_action if self._base_law is None else self._base_law.action(raw)
            action = residual_action(base, action, self.residual["scale"])
        return action, ((frames, state) if self.frame_stack is not None else state)

    def _stacked(self, obs: np.ndarray, frames: np.ndarray | None, episode_start) -> np.ndarray:
        """``VecFrameStack``'s stack after ``obs``: the last ``frames`` shifted by a frame, or at an episode's
        start zeros, with ``obs`` as the newest frame (dtype the model's observation space's)."""
        d = obs.shape[-1]
        space = self.model.observation_space
        if frames is None:
            out = np.zeros(obs.shape[:-1] + (d * self.frame_stack,), dtype=space.dtype)
        else:
            out = np.roll(frames, -d, axis=-1)
            if episode_start is not None:
                start = np.asarray(episode_start, dtype=bool).reshape(obs.shape[:-1])
                out[start] = 0
        out[..., -d:] = obs
        return out

    def __reduce__(self):
        # Pickled as its folder and loaded afresh where it lands (an evaluation worker): the model and a
        # VecNormalize without its env do not pickle themselves.
        return type(self), (str(self.folder),)

    def __repr__(self) -> str:
        return f"LearnedPolicy({str(self.folder)!r})"


def trained_on(folder) -> str:
    """What a saved policy was trained on, for a table's note: the id its metadata names (and the current id
    it is evaluated as, where that differs) and the observation it takes (``"the 17 elements before the wall
    element, fed those"`` for a model trained before it)."""
    policy = LearnedPolicy(folder)
    env_id = policy.metadata.get("env_id", "an unrecorded task")
    now = current_env_id(env_id) if isinstance(env_id, str) else env_id
    text = f"trained on `{env_id}`" + (f" (evaluated as `{now}`)" if now != env_id else "")
    if policy.trained_layout == "pre-wall":
        text += f", on the {policy.observation_size} observation elements before the wall element (fed those)"
    return text


def _load(folder: str, task_id: str | None = None) -> LearnedPolicy:
    return LearnedPolicy(folder)


def find_learned_policies(models_dir) -> dict:
    """``{name: factory}`` for every folder under ``models_dir`` that holds a ``metadata.json`` (sorted by
    name; none if the folder does not exist).  Each factory loads the model where it is called, so it can be
    sent to an evaluation worker (:func:`snake_gym.evaluation.evaluate`)."""
    root = Path(models_dir)
    if not root.is_dir():
        return {}
    return {meta.parent.name: partial(_load, str(meta.parent))
            for meta in sorted(root.glob("*/metadata.json"))}


#: How the tables name a learned policy: this prefix and its folder's name (``learned: family_ppo``).
LEARNED_PREFIX = "learned: "


def learned_name(folder: str) -> str:
    """The display name of the learned policy saved in the folder named ``folder``: ``"learned: <folder>"``."""
    return LEARNED_PREFIX + str(folder)


def named_learned_policies(models_dir) -> dict:
    """:func:`find_learned_policies` under their display names (:func:`learned_name`)."""
    return {learned_name(name): factory for name, factory in find_learned_policies(models_dir).items()}


#: The files of a model folder that make the policy (what :func:`model_digest` reads).
MODEL_FILE_SUFFIXES = (".zip", ".pkl", ".json")


def model_digest(folder) -> str:
    """A digest of a saved policy's files (``model.zip``, ``vecnormalize.pkl``, ``metadata.json``: the folder's
    files ending in :data:`MODEL_FILE_SUFFIXES`), :func:`snake_gym.provenance.files_digest`: which model an
    evaluation ran."""
    from snake_gym.provenance import files_digest

    folder = Path(folder)
    return files_digest([p for p in folder.glob("*") if p.is_file() and p.suffix in MODEL_FILE_SUFFIXES], folder)


def learning_curve(folder):
    """``(timesteps, mean_return)`` arrays from ``folder/learning_curve.csv``, or None if there is none."""
    path = Path(folder) / "learning_curve.csv"
    if not path.is_file():
        return None
    data = np.genfromtxt(path, delimiter=",", names=True)
    return np.atleast_1d(data["timesteps"]), np.atleast_1d(data["mean_return"])
