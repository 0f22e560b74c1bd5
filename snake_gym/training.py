"""Training a learned offset policy with stable-baselines3: the code behind ``scripts/train.py`` and the
training trials of :mod:`snake_gym.sweep`.

* :func:`load_hyperparams` reads an rl-zoo3 YAML entry (``hyperparams/<algo>.yml``, keyed by environment id);
  :mod:`snake_gym.zoo` says how each of its keys is honoured (as rl-zoo3 does) or refused.  The algorithms are
  rl-zoo3's names (:mod:`snake_gym.algorithms`: SB3's, and sb3-contrib's ``ppo_lstm`` and ``tqc``).
* :func:`train` runs one training into a run folder and returns its metadata; ``scripts/train.py`` documents
  what the folder holds (checkpoints, the best evaluated model, logs, ``model.zip``, ``metadata.json``, the
  learning curve) and how a run resumes.

Seeds: the training environments are seeded ``10 * seed + i`` (at most 10 of them) and the evaluation
environment ``900 + seed``, so training seeds 0-89 stay below the tuning seeds (1000 up) and the evaluation
seeds (100000 up), and no two training seeds share a world's stream.  (SB3 seeds the model's environment with
the model's own seed, ``seed + i``, when it builds or loads it: :func:`train` seeds the worlds again after it.
Runs trained before 2026-12-24 had ``seed + i``, so seeds k and k + 1 shared all their worlds but one; their
metadata has no ``world_seeds``.)
"""

from __future__ import annotations

import datetime
import json
import os
import re
import signal
import sys
import time
from pathlib import Path

import numpy as np

import snake_gym  # noqa: F401  (registers the tasks)
from snake_gym.algorithms import ALGOS, algo_name, algorithm_class, class_name
from snake_gym.atomic_files import replacing, save_figure, write_text
from snake_gym.provenance import commit, stack
from snake_gym.zoo import (ZOO_KEYS, TrainingError, ZooKeyError, linear_schedule, literal_call,  # noqa: F401
                           literal_or_word, load_hyperparams, named_entries, run_settings, wrapper_class)

#: The project folder when running from a checkout (hyperparams/, runs/, models/ beside the package).
ROOT = Path(__file__).resolve().parents[1]
#: What a run folder holds that makes a model folder (:mod:`snake_gym.learned`): ``--ship`` and the sweeps copy it
#: (a curriculum's ``curriculum.json``, its sampler and the kinds it played over the training, where there is one).
SHIPPED_FILES = ("model.zip", "vecnormalize.pkl", "metadata.json", "learning_curve.csv", "learning_curve.png",
                 "curriculum.json")
#: The shipped hyperparameter files, one per algorithm (``ppo.yml``), rl-zoo3's format.
HYPERPARAMS = Path(__file__).resolve().with_name("hyperparams")
#: Training seeds go up to here: a run's environments are seeded ``10 * seed + i`` and its evaluation
#: environment ``900 + seed``, all below 1000, where the tuning seeds start.
MAX_TRAINING_SEED = 89
#: A training's worlds at most: those of seed k are seeded ``10 * k + i``, apart from seed k + 1's.
WORLDS_PER_SEED = 10


def check_shippable(ship, trained_at: str) -> None:
    """Refuse to ship into the checkout's ``models/`` a model trained at a commit with uncommitted changes
    (``-dirty``) or at none: a shipped model records the clean commit it was trained at.  Elsewhere (a
    scratch folder) anything goes.

    Raises:
        TrainingError: the model would be shipped into ``models/`` from a dirty or unknown commit.
    """
    inside = Path(ship).resolve().is_relative_to((ROOT / "models").resolve())
    if inside and (trained_at.endswith("-dirty") or trained_at in ("", "unknown")):
        raise TrainingError(f"a model shipped to {ship} must record the clean commit it was trained at, not "
                            f"{trained_at!r}: commit the changes first (or ship elsewhere)")


def default_hyperparams(algo: str) -> Path:
    """The shipped hyperparameter file of ``algo`` (:data:`HYPERPARAMS`)."""
    return HYPERPARAMS / f"{algo}.yml"


#: The kinds of vectorised environment :func:`make_envs` makes.
VEC_ENVS = ("auto", "thread", "subproc", "dummy")


def make_envs(env_id: str, hp: dict, n_envs: int, seed: int, eval_env: bool = False, vec_env: str = "auto",
              num_threads: int | None = None, settings=None, normalize_stats: Path | None = None,
              algo: str = "ppo"):
    """The vectorised environments of a run: ``n_envs`` copies seeded ``seed + i``, as
    :class:`snake_gym.sb3.ThreadVecEnv` (``vec_env="thread"``: one process, the worlds stepped on
    ``num_threads`` threads, by default one per core; it keeps the episode statistics ``Monitor`` keeps), in
    worker processes (``"subproc"``, SB3's ``SubprocVecEnv`` with forkserver) or one after another in this process
    (``"dummy"``, SB3's ``DummyVecEnv``); ``"auto"`` takes threads for more than one copy.  Around them, as
    rl-zoo3 builds them (:mod:`snake_gym.zoo`): the entry's ``vec_env_wrapper``, VecNormalize when it asks (an
    evaluation copy neither updates the statistics nor scales the reward; ``normalize_stats``: a saved
    ``vecnormalize.pkl`` to start from, as a resumed run does), then ``frame_stack``.  ``settings``: the entry's
    :func:`~snake_gym.zoo.run_settings` (made here from ``hp`` for ``algo`` when not given).

    The three give the same episodes (``tests/test_vector.py``), and ``"thread"`` and ``"subproc"`` the same
    training; ``DummyVecEnv`` stores rewards as float32, the other two as float64."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecFrameStack, VecNormalize

    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env must be one of {VEC_ENVS}, got {vec_env!r}")
    if settings is None:
        settings = run_settings(hp, algorithm_class(algo))
    env_kwargs = hp.get("env_kwargs") or {}
    wrap = settings.env_wrapper
    kwargs = dict(env_id=env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs, wrapper_class=wrap)
    if vec_env == "thread" or (vec_env == "auto" and n_envs > 1):
        from snake_gym.sb3 import ThreadVecEnv

        vec = ThreadVecEnv(env_id, n_envs, env_kwargs=env_kwargs, wrapper_class=wrap, num_threads=num_threads,
                           seed=seed)
    elif vec_env == "subproc":
        vec = make_vec_env(**kwargs, vec_env_cls=SubprocVecEnv, vec_env_kwargs={"start_method": "forkserver"})
    else:
        vec = make_vec_env(**kwargs, vec_env_cls=DummyVecEnv)
    if settings.vec_env_wrapper is not None:
        vec = settings.vec_env_wrapper(vec)
    if settings.normalize is not None:
        if normalize_stats is not None:
            vec = VecNormalize.load(str(normalize_stats), vec)
        else:
            options = dict(settings.normalize)
            if eval_env:
                options.update(training=False, norm_reward=False)
            vec = VecNormalize(vec, **{"gamma": 0.99, **options})
    if settings.frame_stack is not None:
        vec = VecFrameStack(vec, settings.frame_stack)
    return vec


def progress_callback(total: int):
    """An SB3 callback reporting the steps towards ``total`` on stderr (:func:`snake_gym.progress.progress`:
    a tqdm bar on a terminal, else a line at every tenth with the time elapsed and left), starting from the
    steps a resumed model already has."""
    from stable_baselines3.common.callbacks import BaseCallback

    from snake_gym.progress import progress

    class Progress(BaseCallback):
        def _on_training_start(self):
            total_steps = max(1, int(total))
            self.bar = progress(total_steps, "training steps", initial=min(self.model.num_timesteps, total_steps),
                                file=sys.stderr)

        def _on_step(self):
            self.bar.update_to(self.model.num_timesteps)
            return True

        def _on_training_end(self):
            self.bar.close()

    return Progress()


def learning_curve_files(run: Path, title: str) -> dict | None:
    """``learning_curve.csv`` and ``.png`` from the EvalCallback's ``evaluations.npz``; the last evaluation."""
    path = run / "evaluations.npz"
    if not path.is_file():
        return None
    data = np.load(path)
    steps, returns = data["timesteps"], data["results"].mean(axis=1)
    with replacing(run / "learning_curve.csv") as tmp:
        np.savetxt(tmp, np.column_stack([steps, returns]), delimiter=",", header="timesteps,mean_return",
                   comments="", fmt=["%d", "%.6g"])
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(steps, returns, marker="o", ms=3)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean evaluation return")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, run / "learning_curve.png", dpi=100)
    plt.close(fig)
    return {"timesteps": int(steps[-1]), "mean_return": float(returns[-1]),
            "best_mean_return": float(returns.max()), "episodes": int(data["results"].shape[1])}


def save_result(model, run: Path, meta: dict) -> None:
    """Write a run's outcome into ``run``, each file atomically: ``model.zip``, ``vecnormalize.pkl`` (if the
    model normalizes), the learning curve (:func:`learning_curve_files`, if it was evaluated) and
    ``metadata.json`` (``meta``, to which it adds ``steps`` and ``last_evaluation``)."""
    with replacing(run / "model.zip") as tmp:
        model.save(tmp)
    vec = model.get_vec_normalize_env()
    if vec is not None:
        with replacing(run / "vecnormalize.pkl") as tmp:
            vec.save(str(tmp))
    meta["steps"] = int(model.num_timesteps)
    meta["last_evaluation"] = learning_curve_files(run, f"{meta['algorithm']} on {meta['env_id']}")
    write_text(run / "metadata.json", json.dumps(meta, indent=1) + "\n")


def callbacks_saving_atomically():
    """stable-baselines3's checkpoint and evaluation callbacks, with every file they save written to a
    temporary name and renamed into place (:mod:`snake_gym.atomic_files`): a run killed at any moment leaves
    complete checkpoints, ``evaluations.npz`` and ``best_model.zip``, never torn ones."""
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback

    class Checkpoints(CheckpointCallback):
        """Saves the VecNormalize statistics, an off-policy learner's replay buffer and the state of the
        entry's stateful callbacks (``stateful``: those with ``checkpoint_state()``, such as the curriculum)
        first and the model last, so that a checkpoint's ``.zip`` only exists with all of them beside it
        (:func:`latest_checkpoint` and :func:`train`'s resume rely on it)."""

        stateful: list = []
        #: ``checkpoints -> dict``: the run's own state saved beside each checkpoint (``rl_model_run_N_steps.json``:
        #: :func:`train` keeps its clock, its resumes and the random streams there); None: no such file.
        run_state = None
        #: Keep only the newest this many checkpoints, deleting the older ones' files once a new one is whole
        #: (None: keep every one).  A sweep's resumable trial keeps one (:mod:`snake_gym.sweep.trials`).
        keep_last: int | None = None

        def _on_step(self) -> bool:
            if self.n_calls % self.save_freq == 0:
                vec = self.model.get_vec_normalize_env()
                if self.save_vecnormalize and vec is not None:
                    with replacing(self._checkpoint_path("vecnormalize_", extension="pkl")) as tmp:
                        vec.save(str(tmp))
                if getattr(self.model, "replay_buffer", None) is not None:
                    with replacing(self._checkpoint_path("replay_buffer_", extension="pkl")) as tmp:
                        with open(tmp, "wb") as f:
                            self.model.save_replay_buffer(f)
                for cb in self.stateful:
                    write_text(self._checkpoint_path(f"{cb.state_name}_", extension="json"),
                               json.dumps(cb.checkpoint_state()) + "\n")
                if self.run_state is not None:
                    write_text(self._checkpoint_path("run_", extension="json"), json.dumps(self.run_state(self)) + "\n")
                with replacing(self._checkpoint_path(extension="zip")) as tmp:
                    self.model.save(tmp)
                if self.keep_last is not None:
                    prune_checkpoints(Path(self.save_path), self.keep_last, newest=self.num_timesteps)
            return True

    class Evaluation(EvalCallback):
        """EvalCallback writing into a hidden folder of the run; each file is moved into the run once whole."""

        def __init__(self, *args, run: Path, **kwargs):
            self.run, self.staging = run, run / ".saving"
            super().__init__(*args, log_path=str(self.staging), best_model_save_path=str(self.staging), **kwargs)

        def _on_step(self) -> bool:
            keep_going = super()._on_step()
            for name in ("evaluations.npz", "best_model.zip"):
                src = self.staging / name
                if src.is_file():
                    with open(src, "rb") as f:
                        os.fsync(f.fileno())
                    os.replace(src, self.run / name)
            return keep_going

    return Checkpoints, Evaluation


_CHECKPOINT_FILE = re.compile(r"rl_model_(?:[A-Za-z0-9_]+_)?(\d+)_steps\.\w+")


def prune_checkpoints(folder: Path, keep: int, newest: int | None = None) -> list[Path]:
    """Delete the files of every checkpoint in ``folder`` but the newest ``keep`` whole ones (a whole one has
    its ``.zip``, written last) up to ``newest`` steps (default: any), and the temporary files a killed writer
    left (``.rl_model_*.tmp-*``); returns what was deleted.  Files of a checkpoint past ``newest`` (of a run
    this one was resumed before: not this run's to judge) or newer than the newest whole one (being written)
    are left alone.  Call it between writes: a temporary file is taken for a dead writer's."""
    if keep < 1:
        raise ValueError(f"keep must be >= 1, got {keep!r}")
    whole = sorted(int(m.group(1)) for p in folder.glob("rl_model_*_steps.zip")
                   if (m := re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name)))
    whole = [n for n in whole if newest is None or n <= newest]
    gone = [p for p in sorted(folder.glob(".rl_model_*")) if ".tmp-" in p.name]
    if len(whole) > keep:
        oldest_kept = whole[-keep]
        gone += [p for p in sorted(folder.iterdir())
                 if (m := _CHECKPOINT_FILE.fullmatch(p.name)) and int(m.group(1)) < oldest_kept]
    for p in gone:
        p.unlink(missing_ok=True)
    return gone


def _generator(state: dict) -> np.random.Generator:
    generator = np.random.Generator(getattr(np.random, state["bit_generator"])())
    generator.bit_generator.state = state
    return generator


def random_streams(vec, eval_vec=None, model=None) -> dict:
    """The random streams a training draws from, as JSON: each training world's ``np_random`` (its contexts,
    start phases and noise), the evaluation worlds' (``eval_vec``), the model's action space's (an off-policy
    learner's first random actions), and the global generators SB3 and torch use (numpy's, Python's, torch's
    CPU one and its CUDA ones where CUDA is in use: the policy's action noise, the minibatches' order).
    :func:`restore_random_streams` sets them back."""
    import random

    import torch

    legacy = np.random.get_state(legacy=False)
    version, internal, gauss = random.getstate()
    out = {"worlds": [g.bit_generator.state for g in vec.get_attr("np_random")],
           "numpy": {**legacy, "state": {"key": legacy["state"]["key"].tolist(), "pos": int(legacy["state"]["pos"])}},
           "python": [version, list(internal), gauss], "torch": torch.get_rng_state().tolist()}
    if eval_vec is not None:
        out["evaluation_worlds"] = [g.bit_generator.state for g in eval_vec.get_attr("np_random")]
    if model is not None and getattr(model.action_space, "_np_random", None) is not None:
        out["action_space"] = model.action_space.np_random.bit_generator.state
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        out["torch_cuda"] = [s.tolist() for s in torch.cuda.get_rng_state_all()]
    return out


def _restore_worlds(vec, states: list, what: str) -> None:
    if len(states) != vec.num_envs:
        raise TrainingError(f"the checkpoint's random streams are of {len(states)} {what}, the run has {vec.num_envs}")
    for i, state in enumerate(states):
        vec.set_attr("np_random", _generator(state), indices=[i])
    vec.unwrapped._reset_seeds()  # the first reset draws from the streams, not from the seeds again


def restore_random_streams(vec, saved: dict, eval_vec=None, model=None) -> None:
    """Set the streams of :func:`random_streams` back: the worlds' (training and, with ``eval_vec``,
    evaluation: then reset without a seed, so that their next episodes continue each stream), the model's
    action space's (with ``model``) and the global ones.

    Raises:
        TrainingError: ``saved`` has another number of worlds than ``vec`` (or ``eval_vec``).
    """
    import random

    import torch

    _restore_worlds(vec, saved["worlds"], "worlds")
    if eval_vec is not None and "evaluation_worlds" in saved:
        _restore_worlds(eval_vec, saved["evaluation_worlds"], "evaluation worlds")
    if model is not None and "action_space" in saved:
        model.action_space._np_random = _generator(saved["action_space"])
    legacy = saved["numpy"]
    np.random.set_state({**legacy, "state": {"key": np.asarray(legacy["state"]["key"], dtype=np.uint32),
                                             "pos": legacy["state"]["pos"]}})
    version, internal, gauss = saved["python"]
    random.setstate((version, tuple(internal), gauss))
    torch.set_rng_state(torch.tensor(saved["torch"], dtype=torch.uint8))
    if "torch_cuda" in saved and torch.cuda.is_available():
        torch.cuda.set_rng_state_all([torch.tensor(x, dtype=torch.uint8) for x in saved["torch_cuda"]])


def latest_checkpoint(run: Path) -> Path:
    """The checkpoint with the most steps in ``run/checkpoints`` (for ``--resume latest``).

    Raises:
        TrainingError: there is none.
    """
    found = sorted(((int(m.group(1)), p) for p in (run / "checkpoints").glob("rl_model_*_steps.zip")
                    if (m := re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name))), key=lambda sp: sp[0])
    if not found:
        raise TrainingError(f"--resume latest: no checkpoint in {run / 'checkpoints'}")
    return found[-1][1]


def resumed_policy(checkpoint: Path, policy) -> dict | None:
    """The ``custom_objects`` that resume ``checkpoint`` with the entry's ``policy`` (a class, or SB3's name
    of one): None where the checkpoint's own class goes on (the entry names its policy by a name, or names the
    checkpoint's class); for a checkpoint saved with sb3-contrib's ``RecurrentActorCriticPolicy`` and an entry
    whose ``MlpLstmPolicy`` is now :class:`snake_gym.recurrent.SequenceLstmPolicy` (the same parameters and
    computation), that class.

    Raises:
        TrainingError: the entry names another class than the checkpoint's (a run goes on with its policy).
    """
    if not isinstance(policy, type):
        return None
    from stable_baselines3.common.save_util import load_from_zip_file

    saved = load_from_zip_file(checkpoint, load_data=True, device="cpu")[0].get("policy_class")
    if saved is None or saved is policy:
        return None
    if policy.__module__ == "snake_gym.recurrent":
        from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

        if saved is RecurrentActorCriticPolicy and issubclass(policy, saved):
            return {"policy_class": policy}
    raise TrainingError(f"--resume: {checkpoint.name} was trained with the policy {saved.__module__}."
                        f"{saved.__qualname__}, the entry names {policy.__module__}.{policy.__qualname__}: a run goes "
                        f"on with its own policy (train a new run for another)")


def residual_metadata(hp: dict) -> dict | None:
    """The residual baseline and the scale, if the env_wrapper is a ResidualAction: the baseline as
    FixedOffsets arguments, or a scheduled rho's law as its ``theta`` (by offset and feature) beside its
    environment arguments, so that the model keeps the law it learned on whatever is shipped later."""
    for name, kwargs in named_entries(hp.get("env_wrapper")):
        if name.endswith("ResidualAction"):
            from snake_gym.wrappers import baseline_policy

            base = baseline_policy(kwargs.get("baseline", "IV-B position compliance"), hp.get("_env_id"))
            if hasattr(base, "theta"):  # a law of the observation
                record = base.record()
                baseline = {"theta": record["theta"], **record["env_kwargs"]}
            else:
                baseline = {"rho_a": base.rho_a, "rho_phi": base.rho_phi, **base.env_kwargs}
            return {"baseline": baseline, "scale": float(kwargs.get("scale", 0.5))}
    return None


def train(env_id: str, algo: str, hp: dict, run, *, total_steps: int | None = None, seed: int = 0,
          n_envs: int | None = None, vec_env: str = "auto", num_threads: int | None = None,
          eval_freq: int = 10_000, eval_episodes: int = 5,
          checkpoint_freq: int = 20_000, resume: str | None = None, command: str | None = None,
          conf_name: str | None = None, progress: bool = True, torch_threads: int = 1,
          device: str = "cpu", keep_checkpoints: int | None = None) -> dict:
    """Train ``algo`` (one of :data:`ALGOS`, rl-zoo3's names: :mod:`snake_gym.algorithms`) on ``env_id`` with the hyperparameters ``hp`` (an entry of
    :func:`load_hyperparams`, with any overrides applied) into the folder ``run``; returns the metadata it
    writes to ``run/metadata.json``.

    Args:
        total_steps: environment steps in all (default: the entry's ``n_timesteps``, else 100000).
        seed: 0-89 (module docstring).
        n_envs: vectorised environments, at most 10 (default: the entry's ``n_envs``, else one per core up
            to 10).
        vec_env: ``"auto"``, ``"thread"``, ``"subproc"`` or ``"dummy"`` (:func:`make_envs`).
        num_threads: threads of a ``"thread"`` vector env (default: the cores this process may use).
        eval_freq: evaluate every this many steps.
        eval_episodes: episodes an evaluation runs.
        checkpoint_freq: save a checkpoint every this many steps.
        resume: a checkpoint ``.zip`` to carry on from, or ``"latest"`` (the run's newest).  Beside it,
            ``rl_model_run_N_steps.json`` (written with every checkpoint) carries the clock, the steps of
            earlier resumes and the random streams (:func:`random_streams`), so that the resumed run goes on
            drawing where the checkpoint left off (the episodes under way are not finished: a resumed run is
            not the uninterrupted one); a checkpoint without it (older code) resumes with the worlds seeded
            again.
        command: the command line to record (default: this process's).
        progress: report the steps on stderr (a bar on a terminal, else a line at every tenth).
        torch_threads: torch's threads (1 where the cores run the environments).
        device: torch's device for the networks (``"cpu"``, ``"cuda"``).
        keep_checkpoints: keep only the newest this many checkpoints (None: every one).

    Ctrl-C (SIGINT) stops the training and saves what there is (``metadata["interrupted"]``).

    Raises:
        ValueError: an unknown algorithm, a seed outside 0-89, or an unknown ``vec_env``.
        TrainingError: ``resume`` names no usable checkpoint, or one of another policy class than the entry
            names (:func:`resumed_policy`); a key of ``hp`` is refused or unknown
            (:func:`snake_gym.zoo.run_settings`).
    """
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    algo = algo_name(algo)
    if not 0 <= int(seed) <= MAX_TRAINING_SEED:
        raise ValueError(f"seed must be in 0-{MAX_TRAINING_SEED} (training seeds 10*seed+i and 900+seed stay below "
                         f"1000), got {seed!r}")
    hp = {**hp, "_env_id": env_id}
    total = int(total_steps if total_steps is not None else hp.get("n_timesteps", 100_000))
    n_envs = int(n_envs or hp.get("n_envs") or min(os.cpu_count() or 1, WORLDS_PER_SEED))
    if not 1 <= n_envs <= WORLDS_PER_SEED:
        raise ValueError(f"n_envs must be in 1-{WORLDS_PER_SEED} (the worlds of training seed k are seeded 10*k+i: "
                         f"more would share the next seed's), got {n_envs}")
    run = Path(run)
    run.mkdir(parents=True, exist_ok=True)

    import stable_baselines3
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.logger import configure

    torch.set_num_threads(torch_threads)
    algo_cls = algorithm_class(algo)
    settings = run_settings(hp, algo_cls)  # every key checked before anything is built
    stats = saved_state = None
    entry_callbacks = [cls(**kwargs) for cls, kwargs in settings.callbacks]  # the entry's own (rl-zoo3's callback)
    # A callback with a state of its own (the curriculum) keeps it in the run, and in every checkpoint.
    stateful = [cb for cb in entry_callbacks if hasattr(cb, "checkpoint_state")]
    if resume:  # everything a resume needs is found before anything is built or any file of the run moved
        checkpoint = latest_checkpoint(run) if resume == "latest" else Path(resume)
        if not checkpoint.is_file():
            raise TrainingError(f"--resume: no checkpoint {checkpoint}")
        beside = lambda kind, ext: checkpoint.with_name(  # noqa: E731
            checkpoint.name.replace("rl_model_", f"rl_model_{kind}_").replace(".zip", ext))
        if settings.normalize is not None:
            stats = beside("vecnormalize", ".pkl")
            if not stats.is_file():
                raise TrainingError(f"no VecNormalize statistics beside {checkpoint} (looked for {stats.name})")
        from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

        buffer = beside("replay_buffer", ".pkl")  # an off-policy learner goes on with its memory
        if issubclass(algo_cls, OffPolicyAlgorithm) and not buffer.is_file():
            raise TrainingError(f"no replay buffer beside {checkpoint} (looked for {buffer.name}): an "
                                f"off-policy run resumed without it would train on an empty buffer")
        for cb in stateful:
            saved = beside(cb.state_name, ".json")
            if not saved.is_file():
                raise TrainingError(f"no {cb.state_name} state beside {checkpoint} (looked for {saved.name})")
            cb.resume_state = json.loads(saved.read_text())
        saved_run = beside("run", ".json")
        saved_state = json.loads(saved_run.read_text()) if saved_run.is_file() else None
        custom = resumed_policy(checkpoint, settings.policy)
    env = make_envs(env_id, hp, n_envs, seed=10 * seed, vec_env=vec_env, num_threads=num_threads,
                    settings=settings, normalize_stats=stats)
    eval_env = make_envs(env_id, hp, 1, seed=900 + seed, eval_env=True, settings=settings)
    model = None
    try:  # the worlds and the logger's files are closed however the training ends (a corrupt checkpoint, ...)
        if resume:
            model = algo_cls.load(checkpoint, env=env, device=device, custom_objects=custom)
            if issubclass(algo_cls, OffPolicyAlgorithm):  # the one test of both: the buffer required, then loaded
                with open(buffer, "rb") as f:
                    model.load_replay_buffer(f)
            print(f"resuming from {checkpoint} at {model.num_timesteps} steps", flush=True)
        else:
            model = algo_cls(settings.policy, env, seed=seed, device=device,
                             policy_kwargs=settings.policy_kwargs, verbose=0, **settings.algo_kwargs)
        # SB3 seeds the model's environment with the model's seed (``seed + i``, at its construction and at
        # load), which would give training seeds k and k+1 all worlds but one in common: the worlds get their
        # own seeds again, 10 * seed + i, as the module docstring has it.
        env.seed(10 * seed)
        if saved_state is not None:
            restore_random_streams(env, saved_state["random"], eval_vec=eval_env, model=model)
        resumed_at = [*(saved_state or {}).get("resumed_at", []), int(model.num_timesteps)] if resume else []
        # The code of each part of the run: where it began, and the package's digest and commit there (a part
        # before a checkpoint of older code, which kept none: unknown).
        from snake_gym.evaluation import code_digest

        segments = (saved_state or {}).get("segments") or ([{"steps": 0, "code": "unknown", "commit": "unknown"}]
                                                            if resume else [])
        segments = [*segments, {"steps": int(model.num_timesteps), "code": code_digest(), "commit": commit(),
                                "policy": f"{type(model.policy).__module__}.{type(model.policy).__qualname__}"}]
        formats = ["csv"]
        try:
            import tensorboard  # noqa: F401

            formats.append("tensorboard")
        except ImportError:
            pass
        progress_csv = run / "logs" / "progress.csv"
        if resume and progress_csv.is_file():  # SB3's CSV logger starts the file afresh: keep the old one
            os.replace(progress_csv, run / "logs" / f"progress_until_{model.num_timesteps}.csv")
        model.set_logger(configure(str(run / "logs"), formats))
        Checkpoints, Evaluation = callbacks_saving_atomically()
        evaluation = Evaluation(eval_env, run=run, eval_freq=max(eval_freq // n_envs, 1),
                                n_eval_episodes=eval_episodes, deterministic=True, verbose=0)
        if resume and (run / "evaluations.npz").is_file():  # keep the learning curve up to the checkpoint
            old = np.load(run / "evaluations.npz")
            keep = old["timesteps"] <= model.num_timesteps
            evaluation.evaluations_timesteps = list(old["timesteps"][keep])
            evaluation.evaluations_results = [list(r) for r in old["results"][keep]]
            evaluation.evaluations_length = [list(n) for n in old["ep_lengths"][keep]]
            if evaluation.evaluations_results:  # best_model.zip stays the best of the whole run
                evaluation.best_mean_reward = float(max(np.mean(r) for r in evaluation.evaluations_results))
        # The evaluation before the checkpoint: a checkpoint at N steps then implies the evaluation due at N is
        # saved, so a run killed between the two loses neither.
        checkpoints = Checkpoints(max(checkpoint_freq // n_envs, 1), str(run / "checkpoints"), save_vecnormalize=True)
        checkpoints.stateful = stateful
        checkpoints.keep_last = keep_checkpoints
        for cb in stateful:
            cb.state_path = run / f"{cb.state_name}.json"
        callbacks = [evaluation, checkpoints, *entry_callbacks]
        if progress:
            callbacks.append(progress_callback(total))
        meta = {"algorithm": class_name(algo), "algo": algo, "env_id": env_id, "env_kwargs": hp.get("env_kwargs") or {},
                "residual": residual_metadata(hp),
                "command": command if command is not None else " ".join(["python", *sys.argv]),
                "seed": seed, "commit": commit(), "date": datetime.date.today().isoformat(),
                "hyperparams": {k: v for k, v in hp.items() if not k.startswith("_")}, "conf": conf_name,
                "n_envs": n_envs, "vec_env": type(env.unwrapped).__name__,
                "total_steps": total, "cpu_count": os.cpu_count(),
                "stable_baselines3": stable_baselines3.__version__, "stack": stack()}
        if meta["residual"] is not None:  # the interface a residual policy needs is its baseline's
            meta["env_kwargs"] = {**meta["env_kwargs"], **{k: v for k, v in meta["residual"]["baseline"].items()
                                                           if k not in ("rho_a", "rho_phi", "theta")}}
        earlier_s = 0.0  # a resumed run adds the time the run before it took (to its last checkpoint, if killed)
        if saved_state is not None:
            earlier_s = float(saved_state["wall_s"])
        elif resume and (run / "metadata.json").is_file():
            earlier_s = json.loads((run / "metadata.json").read_text()).get("wall_s", 0.0)
        wall = time.perf_counter()
        checkpoints.run_state = lambda cb: {"steps": int(cb.num_timesteps), "resumed_at": resumed_at,
                                            "segments": segments,
                                            "wall_s": round(time.perf_counter() - wall + earlier_s, 1),
                                            "random": random_streams(cb.training_env, eval_env, cb.model)}
        interrupted = False
        # Ctrl-C (SIGINT) saves: also where the shell that started us ignores it (a background job of a script).
        # Only the main thread may set a handler (a Ray worker runs tasks in another).
        previous_handler = signal.signal(signal.SIGINT, signal.default_int_handler) if threading_is_main() else None
        try:
            model.learn(total - model.num_timesteps, callback=CallbackList(callbacks), reset_num_timesteps=False)
        except KeyboardInterrupt:
            interrupted = True
            print(f"\ninterrupted at {model.num_timesteps} steps; saving", flush=True)
        finally:
            if previous_handler is not None:  # the caller's handling of Ctrl-C, as it was
                signal.signal(signal.SIGINT, previous_handler)
        meta["wall_s"] = round(time.perf_counter() - wall + earlier_s, 1)
        meta["interrupted"] = interrupted
        meta["resumed_at"] = resumed_at  # the steps at which it was resumed, and the time it had taken before
        meta["segments"] = segments
        meta["earlier_wall_s"] = round(earlier_s, 1)
        meta["world_seeds"] = [10 * seed + i for i in range(n_envs)]
        save_result(model, run, meta)
    finally:
        if model is not None and getattr(model, "_logger", None) is not None:
            model.logger.close()  # SB3's CSV (and TensorBoard) files, else left open until collected
        for vec in (env, eval_env):
            try:
                vec.close()
            except (EOFError, BrokenPipeError, ConnectionResetError):  # workers already ended by the Ctrl-C
                pass
    return meta


def threading_is_main() -> bool:
    """Whether this is the main thread (the only one that may set a signal handler)."""
    import threading

    return threading.current_thread() is threading.main_thread()
