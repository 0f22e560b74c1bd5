"""Sweeps: many trainings and fixed-offset evaluations at once, on Ray (a local instance, or any cluster), with
the results merged into the evaluation's tables and plots.  ``scripts/sweep.py`` is the command line.

A sweep is a list of *trials*, each a JSON-able configuration that names what it runs:

* ``{"kind": "train", ...}`` (:func:`training_trials`): train one algorithm on one task from one seed with
  the hyperparameters of an rl-zoo3 entry and any overrides (:func:`snake_gym.training.train`), then
  evaluate the final model on that task over the evaluation seeds (:func:`snake_gym.evaluation.evaluate`).
  Trials that differ only in the training seed are one *policy* in the tables, its cells pooling the
  evaluation episodes of every seed.
* ``{"kind": "fixed_rho", ...}`` (:func:`grid_trials`): one point of the fixed-offset grid
  (:data:`baselines.TUNING_GRID`) on one task over the tuning seeds, as ``scripts/tune_fixed_offsets.py``
  runs them; the merged result is a ``fixed_offsets.json`` in that script's format.
* ``{"kind": "baseline", ...}`` (:func:`baseline_trials`): a hand-designed policy of :mod:`baselines` (by
  the name ``scripts/evaluate.py`` gives it, such as ``best fixed rho``) on one task over the same evaluation
  seeds, so that the trained policies' tables have the baselines beside them.

:func:`run_sweep` runs the trials and writes, in its output folder:

* ``trials/<id>.json``: one file per finished (or finally failed) trial: its configuration, status, attempts
  and their errors, the host and wall time, the code it ran (a digest of ``snake_gym`` and ``baselines``, and
  where the worker imported ``snake_gym`` from) and its episode records; written by the driver as each result
  comes in, whole or not at all.
* ``models/<id>/``: a training trial's model folder (``model.zip``, ``vecnormalize.pkl``, ``metadata.json``,
  ``learning_curve.csv``/``.png``), which ``scripts/evaluate.py --models <out>/models`` evaluates like any
  shipped policy (:mod:`snake_gym.learned`).
* the evaluation's files for the baseline and training trials (:mod:`snake_gym.report`), a row per policy:
  ``summary.md``, ``summary.csv``, ``summary.json``, ``episodes.csv`` (with the trial and training seed of
  every episode), ``bars.png``;
  ``trials.csv`` with every trial's configuration, status and headline figures; and, with grid trials,
  ``fixed_offsets.json`` and the grid's table in ``summary.md``.

**Where trials run.**  ``backend="ray"`` submits each trial as a Ray task with ``cpus_per_trial`` CPUs (and
``gpus_per_trial`` GPUs) reserved, so Ray runs as many at once as the cluster has room for; the results come
back to the driver through Ray's object store, so no storage shared between nodes is needed: the output
folder is the driver's.  With no ``address`` (and no ``RAY_ADDRESS`` in the environment) a local Ray is
started for the sweep and stopped after it; ``address="auto"`` joins the cluster running on this machine
(``ray start --head``), ``"ray://host:10001"`` or ``"host:6379"`` a remote one.  The nodes need the
package's dependencies installed; the package itself is either installed there too (the same version), or
shipped from the driver with ``ship_code=True`` (a ``runtime_env`` of ``py_modules``: ``snake_gym`` and
``baselines`` as the driver has them).  ``backend="serial"`` runs the trials one after another in this
process, with the same results (the sweep's measure of what Ray saves).

A trial with one CPU trains with its environments in its own process (``vec_env="dummy"``), so a trial's
result does not depend on where or beside what it runs; with more, in worker processes (``"subproc"``).

**Why Ray tasks and not Ray Tune.**  The trials are a fixed grid, with no search algorithm or early stopping
for Tune to add; results of about 220 kB come back through the object store without the shared storage a
multi-node Tune run needs; and the driver, which holds every result, keeps them in its own folder as they
arrive, so resuming needs only that folder.

**Resuming and failures.**  Every finished trial is in ``trials/``; running the same sweep again skips
those (their configuration names them: the id is a digest of it) and runs the rest, including the trials
that failed.  A trial whose code digest differs from the driver's is refused unless ``restart=True``
discards the folder's trials.  A trial that raises, or whose worker dies (a crash, a lost node), is
submitted again, up to ``retries`` more times; one that still fails is recorded with its errors and the
others go on.  A trial killed halfway starts again from its beginning.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import shutil
import socket
import sys
import tempfile
import time
import traceback
from pathlib import Path

from snake_gym.atomic_files import write_bytes, write_text
from snake_gym.evaluation import code_digest
from snake_gym.provenance import commit, stack

#: The trial kinds, by the ``kind`` of their configuration.
KINDS = ("train", "fixed_rho", "baseline")
#: Training seeds a sweep may use (snake_gym.training: 10*seed+i and 900+seed stay below the tuning seeds).


class SweepError(RuntimeError):
    """A sweep that cannot start (refused output folder, bad trials) or whose every trial failed."""


class InjectedFailure(RuntimeError):
    """Raised by a trial whose configuration has ``fail_attempts >= attempt`` (for testing the retries).

    ``crash_attempts >= attempt`` instead ends the worker's process outright (``os._exit``), as a crash or a
    lost node would: for testing that path on Ray (under ``backend="serial"`` it would end the driver, so it
    is refused there)."""


# ---------------------------------------------------------------------------------------------- trials
def _digest(obj, n: int = 8) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:n]


def trial_id(config: dict) -> str:
    """A trial's name: readable, and ending in a digest of its whole configuration, so that two trials with
    the same name ran the same thing."""
    task = config["env_id"].split("/")[-1].removesuffix("-v0")
    if config["kind"] == "train":
        head = f"{config['algo']}_{task}_seed{config['seed']}"
    elif config["kind"] == "fixed_rho":
        head = f"rho_{task}_{config['phase_reference']}_{config['rho_a']:g}_{config['rho_phi']:g}"
    elif config["kind"] == "baseline":
        head = f"base_{task}_{''.join(ch if ch.isalnum() else '-' for ch in config['policy'])}"
    else:
        raise ValueError(f"unknown trial kind {config.get('kind')!r}; the kinds are {KINDS}")
    return f"{head}_{_digest(config)}"


def _env_id(task: str) -> str:
    import snake_gym

    env_id = task if "/" in task else f"SnakeGym/{task}"
    if env_id not in snake_gym.ENV_IDS:
        raise ValueError(f"unknown task {task!r}; the tasks are {sorted(snake_gym.ENV_IDS)}")
    return env_id


def _apply(hp: dict, key: str, value) -> dict:
    """``hp`` with ``key`` set: a hyperparameter, or ``env_kwargs.NAME`` for an environment argument."""
    hp = dict(hp)
    if key.startswith("env_kwargs."):
        hp["env_kwargs"] = {**(hp.get("env_kwargs") or {}), key.split(".", 1)[1]: value}
    elif key in ("n_timesteps",):
        raise ValueError("set the training steps with steps=, not an override of n_timesteps")
    else:
        hp[key] = value
    return hp


def training_trials(algos, tasks, seeds, steps: int, overrides: dict | None = None, conf=None,
                    eval_episodes: int = 10, eval_freq: int | None = None, n_envs: int | None = None) -> list[dict]:
    """The training trials of ``algos x tasks x seeds x`` every combination of ``overrides``.

    Args:
        algos: algorithm names (:data:`snake_gym.training.ALGOS`).
        tasks: task names (``PoleClimb-v0``) or ids.
        seeds: training seeds, 0-89.
        steps: environment steps per training.
        overrides: ``{key: [values]}``: each key a hyperparameter of the rl-zoo3 entry (``learning_rate``) or
            ``env_kwargs.NAME``; every combination of the values is a variant.
        conf: the rl-zoo3 YAML file, or ``{algo: file}`` (default, and for an algorithm the dict leaves out:
            ``snake_gym/hyperparams/<algo>.yml``); read here, on the driver, so the nodes need no files beyond the package.
        eval_episodes: evaluation episodes after training (the evaluation seeds 100000 up).
        eval_freq: the training's own evaluations every this many steps (default: five in the run, for the
            learning curve).
        n_envs: vectorised environments per training (default: the entry's ``n_envs``).

    Raises:
        ValueError: an unknown algorithm or task, a seed outside 0-89, fewer than 1 step or episode, or an
            override that is not a list of values.
    """
    from snake_gym.training import ALGOS, MAX_TRAINING_SEED, default_hyperparams, load_hyperparams

    if steps < 1 or eval_episodes < 1:
        raise ValueError(f"steps and eval_episodes must be >= 1, got {steps!r}, {eval_episodes!r}")
    overrides = dict(overrides or {})
    for key, values in overrides.items():
        if not isinstance(values, (list, tuple)) or not values:
            raise ValueError(f"override {key!r} must be a non-empty list of values, got {values!r}")
    variants = [dict(zip(overrides, combo)) for combo in itertools.product(*overrides.values())]
    trials = []
    for algo in algos:
        if algo not in ALGOS:
            raise ValueError(f"unknown algorithm {algo!r}; the algorithms are {ALGOS}")
        given = conf.get(algo) if isinstance(conf, dict) else conf
        path = Path(given) if given else default_hyperparams(algo)
        if not path.is_file():
            raise ValueError(f"no hyperparameter file {path}: pass conf= (--conf) an rl-zoo3 YAML")
        for task in tasks:
            env_id = _env_id(task)
            base = load_hyperparams(path, env_id)  # a TrainingError (a ValueError) names what is missing
            for variant in variants:
                hp = base
                for key, value in variant.items():
                    hp = _apply(hp, key, value)
                for seed in seeds:
                    if not (isinstance(seed, int) and 0 <= seed <= MAX_TRAINING_SEED):
                        raise ValueError(f"training seeds must be integers in 0-{MAX_TRAINING_SEED}, got {seed!r}")
                    trials.append({"kind": "train", "algo": algo, "env_id": env_id, "seed": seed,
                                   "steps": int(steps), "overrides": variant, "hp": hp, "conf": path.name,
                                   "eval_episodes": int(eval_episodes),
                                   "eval_freq": int(eval_freq or max(steps // 5, 1)), "n_envs": n_envs})
    return trials


def grid_trials(tasks, n_seeds: int = 6, points=None) -> list[dict]:
    """One trial per grid point and task over the tuning seeds 1000 up, as ``scripts/tune_fixed_offsets.py``
    searches them.

    Args:
        points: ``(phase_reference, rho_a, rho_phi)`` triples (default: every point of
            :data:`baselines.TUNING_GRID`).

    Raises:
        ValueError: an unknown task or phase reference, or fewer than one seed or point.
    """
    from baselines import tuning_grid
    from snake_gym.evaluation import TUNING_SEED_START

    if n_seeds < 1:
        raise ValueError(f"the grid needs at least one seed per point, got {n_seeds!r}")
    points = list(tuning_grid() if points is None else points)
    if not points:
        raise ValueError("the grid needs at least one point")
    for ref, rho_a, rho_phi in points:
        if ref not in ("estimate", "command"):
            raise ValueError(f"phase_reference must be 'estimate' or 'command', got {ref!r}")
    seeds = list(range(TUNING_SEED_START, TUNING_SEED_START + n_seeds))
    return [{"kind": "fixed_rho", "env_id": _env_id(task), "phase_reference": ref, "rho_a": float(rho_a),
             "rho_phi": float(rho_phi), "seeds": seeds}
            for task in tasks for ref, rho_a, rho_phi in points]


def baseline_policies() -> dict:
    """The baselines a sweep can evaluate, by the names ``scripts/evaluate.py`` gives them: the paper's three
    controllers, and the tuned fixed offsets by return and by success rate (factories that pick per task)."""
    from baselines import named_baselines

    return named_baselines()


def baseline_trials(policies, tasks, eval_episodes: int = 10) -> list[dict]:
    """One trial per baseline of ``policies`` (names of :func:`baseline_policies`) and task, on the
    ``eval_episodes`` evaluation seeds a training trial is evaluated on.

    Raises:
        ValueError: an unknown baseline or task, or fewer than one episode.
    """
    known = baseline_policies()
    if eval_episodes < 1:
        raise ValueError(f"eval_episodes must be >= 1, got {eval_episodes!r}")
    for name in policies:
        if name not in known:
            raise ValueError(f"unknown baseline {name!r}; the baselines are {list(known)}")
    return [{"kind": "baseline", "policy": name, "env_id": _env_id(task), "eval_episodes": int(eval_episodes)}
            for name in policies for task in tasks]


def policy_label(config: dict) -> str:
    """The policy a trial belongs to in the tables: a baseline's name, or a training's algorithm and overrides
    (not its seed)."""
    if config["kind"] == "baseline":
        return config["policy"]
    label = config["algo"].upper()
    if config.get("overrides"):
        label += " " + " ".join(f"{k}={v}" for k, v in sorted(config["overrides"].items()))
    return label


# ---------------------------------------------------------------------------------------------- running one
def run_trial(config: dict, attempt: int = 1, cpus: int = 1, gpus: float = 0) -> dict:
    """Run one trial where this is called (a Ray worker, or the driver) and return its result: the episode
    records, a training trial's model files (as bytes, to travel back to the driver) and metadata, the host,
    the wall time and the code digest.

    Raises:
        InjectedFailure: the configuration asks this attempt to fail (``fail_attempts``).
        ValueError: an unknown trial kind.
    """
    import snake_gym
    from snake_gym.evaluation import Task, evaluate, evaluation_seeds

    start = time.perf_counter()
    if config.get("fail_attempts", 0) >= attempt:
        raise InjectedFailure(f"attempt {attempt} of {trial_id(config)} fails on purpose "
                              f"(fail_attempts={config['fail_attempts']})")
    if config.get("crash_attempts", 0) >= attempt:
        os._exit(70)  # the worker's process ends here, without a word back (InjectedFailure's docstring)
    task = Task(config["env_id"].split("/")[-1], config["env_id"])

    result = {"host": socket.gethostname(), "pid": os.getpid(), "code": code_digest(), "stack": stack(),
              "package": str(Path(snake_gym.__file__).parent), "files": {}, "training": None}
    if config["kind"] == "train":
        from snake_gym.learned import LearnedPolicy
        from snake_gym.training import SHIPPED_FILES, train

        with tempfile.TemporaryDirectory(prefix="snake_gym_trial_") as folder:
            run = Path(folder)
            meta = train(config["env_id"], config["algo"], config["hp"], run, total_steps=config["steps"],
                         seed=config["seed"], n_envs=config.get("n_envs"),
                         vec_env="dummy" if cpus <= 1 else "subproc", eval_freq=config["eval_freq"],
                         checkpoint_freq=config["steps"], command=f"snake_gym.sweep trial {trial_id(config)}",
                         conf_name=config.get("conf"), progress=False, device="cuda" if gpus else "cpu")
            if meta["interrupted"]:  # Ctrl-C reached the training: not a result, and not a failure either
                raise KeyboardInterrupt(f"{trial_id(config)} interrupted at {meta['steps']} steps")
            policy = LearnedPolicy(run)
            results = evaluate({"trained": policy}, [task], evaluation_seeds(config["eval_episodes"]))
            result["files"] = {name: (run / name).read_bytes() for name in SHIPPED_FILES if (run / name).is_file()}
            result["training"] = meta
    elif config["kind"] == "fixed_rho":
        from baselines import FixedOffsets

        policy = FixedOffsets(config["rho_a"], config["rho_phi"], phase_reference=config["phase_reference"])
        results = evaluate({"grid": policy}, [task], config["seeds"])
    elif config["kind"] == "baseline":
        results = evaluate({config["policy"]: baseline_policies()[config["policy"]]}, [task],
                           evaluation_seeds(config["eval_episodes"]))
    else:
        raise ValueError(f"unknown trial kind {config.get('kind')!r}; the kinds are {KINDS}")
    result["records"] = [r.record for r in results]
    result["wall_s"] = round(time.perf_counter() - start, 2)
    return result


def _record_to_json(record) -> dict:
    d = dataclasses.asdict(record)
    d.pop("trace", None)
    return d


def _record_from_json(d: dict):
    from snake_gym.evaluation import EpisodeRecord

    return EpisodeRecord(**d)


# ---------------------------------------------------------------------------------------------- the store
class TrialStore:
    """The output folder's record of finished trials (``trials/<id>.json``, ``models/<id>/``; module docstring)."""

    def __init__(self, out):
        self.out = Path(out)
        self.trials_dir, self.models_dir = self.out / "trials", self.out / "models"

    def path(self, tid: str) -> Path:
        return self.trials_dir / f"{tid}.json"

    def load(self, tid: str) -> dict | None:
        """The stored entry of trial ``tid``, or None (also for a file that is not a whole entry)."""
        try:
            return json.loads(self.path(tid).read_text())
        except (OSError, ValueError):
            return None

    def save(self, tid: str, config: dict, status: str, attempts: int, errors: list, result: dict | None) -> dict:
        """Write a trial's entry: its model files first, its ``.json`` last (the mark that it finished)."""
        entry = {"id": tid, "config": config, "status": status, "attempts": attempts, "errors": errors,
                 "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        if result is not None:
            files = result.get("files") or {}
            if files:
                folder = self.models_dir / tid
                folder.mkdir(parents=True, exist_ok=True)
                for name, data in files.items():
                    write_bytes(folder / name, data)
            entry.update(host=result["host"], wall_s=result["wall_s"], code=result["code"],
                         package=result.get("package"), stack=result.get("stack"),
                         training=result.get("training"), model=f"models/{tid}" if files else None,
                         records=[_record_to_json(r) for r in result["records"]])
        self.trials_dir.mkdir(parents=True, exist_ok=True)
        write_text(self.path(tid), json.dumps(entry, indent=1, allow_nan=True, default=str) + "\n")
        return entry

    def clear(self) -> None:
        for folder in (self.trials_dir, self.models_dir):
            shutil.rmtree(folder, ignore_errors=True)


# ---------------------------------------------------------------------------------------------- backends
def _error_text(err: BaseException) -> str:
    cause = getattr(err, "cause", None)  # a RayTaskError carries the trial's own exception
    head = f"{type(cause or err).__name__}: {cause or err}".strip()
    lines = str(err).strip().splitlines() if cause is not None else traceback.format_exception(err)
    tail = "".join(line if line.endswith("\n") else line + "\n" for line in lines[-12:])
    return head.splitlines()[0][:500] + "\n" + tail[-3000:]


class _Serial:
    """Runs each trial where it is submitted, in this process: the one-after-another reference."""

    name = "serial"

    def __init__(self, cpus_per_trial: int, gpus_per_trial: float):
        self.cpus, self.gpus, self.done = cpus_per_trial, gpus_per_trial, []

    def submit(self, key, config: dict, attempt: int) -> None:
        if config.get("crash_attempts"):
            raise SweepError("crash_attempts would end this process: it tests Ray's workers, not backend='serial'")
        try:
            self.done.append((key, run_trial(config, attempt, self.cpus, self.gpus), None))
        except Exception as err:  # a failing trial is the sweep's to report, not to stop at
            self.done.append((key, None, _error_text(err)))

    def wait(self):
        return [self.done.pop(0)] if self.done else []

    def running(self) -> int:
        return 0

    def close(self, cancel: bool = False) -> None:
        pass

    def describe(self) -> str:
        return "in this process, one trial after another"


class _Ray:
    """Submits each trial as a Ray task with its resources; the driver retries, so Ray's own retries are off."""

    name = "ray"

    def __init__(self, cpus_per_trial: int, gpus_per_trial: float, address: str | None, num_cpus: int | None,
                 runtime_env: dict | None):
        try:
            import ray
        except ImportError:
            raise SweepError("the Ray backend needs Ray: pip install -e '.[ray]' (or backend='serial')") from None
        self.ray = ray
        self.started = not ray.is_initialized()
        if self.started:
            address = address or os.environ.get("RAY_ADDRESS") or "local"
            kwargs = {"num_cpus": num_cpus} if address == "local" and num_cpus else {}
            ray.init(address=address, runtime_env=runtime_env, include_dashboard=False,
                     logging_level="warning", **kwargs)
        resources = ray.cluster_resources()
        short = [f"{need:g} {name}(s) per trial, the cluster has {resources.get(key, 0):g}"
                 for name, key, need in (("CPU", "CPU", cpus_per_trial), ("GPU", "GPU", gpus_per_trial))
                 if need > resources.get(key, 0)]
        if short:
            if self.started and address == "local":  # a local instance does not grow: nothing would ever run
                ray.shutdown()
                raise SweepError(f"no trial fits on this machine's Ray: {'; '.join(short)}")
            print(f"warning: no node has room for a trial yet ({'; '.join(short)}); the trials wait for an "
                  "autoscaling cluster to add one", file=sys.stderr)
        self.remote = ray.remote(run_trial).options(num_cpus=cpus_per_trial, num_gpus=gpus_per_trial,
                                                    max_retries=0, retry_exceptions=False)
        self.cpus, self.gpus = cpus_per_trial, gpus_per_trial
        self.pending: dict = {}

    def submit(self, key, config: dict, attempt: int) -> None:
        self.pending[self.remote.remote(config, attempt, self.cpus, self.gpus)] = key

    def wait(self):
        if not self.pending:
            return []
        ready, _ = self.ray.wait(list(self.pending), num_returns=1, timeout=1.0)  # 1 s: Ctrl-C gets through
        out = []
        for ref in ready:
            key = self.pending.pop(ref)
            try:
                out.append((key, self.ray.get(ref), None))
            except Exception as err:  # RayTaskError (the trial raised), WorkerCrashedError, NodeDiedError...
                out.append((key, None, _error_text(err)))
        return out

    def running(self) -> int:
        return len(self.pending)

    def close(self, cancel: bool = False) -> None:
        if cancel:
            for ref in self.pending:
                try:
                    self.ray.cancel(ref, force=True)
                except Exception:  # already finished or gone with its worker
                    pass
        self.pending.clear()
        if self.started:
            self.ray.shutdown()

    def describe(self) -> str:
        resources = self.ray.cluster_resources()
        nodes = len([n for n in self.ray.nodes() if n.get("Alive")])
        return (f"on Ray: {nodes} node(s), {resources.get('CPU', 0):g} CPUs, {resources.get('GPU', 0):g} GPUs; "
                f"{self.cpus} CPU(s) and {self.gpus:g} GPU(s) per trial")


# ---------------------------------------------------------------------------------------------- the sweep
def run_sweep(trials: list[dict], out, *, backend: str = "ray", address: str | None = None,
              num_cpus: int | None = None, cpus_per_trial: int = 1, gpus_per_trial: float = 0, retries: int = 2,
              ship_code: bool = False, runtime_env: dict | None = None, restart: bool = False,
              progress: bool = True, meta: dict | None = None, log=None) -> dict:
    """Run the ``trials`` that ``out`` has not finished, keep each result there as it comes in, then write
    the merged tables and plots (module docstring).  Returns ``{"entries": {id: stored entry}, "ran": [ids],
    "skipped": [ids], "failed": [ids], "wall_s": s}``.

    Args:
        backend: ``"ray"`` or ``"serial"`` (in this process).
        address: the Ray cluster to join (default ``RAY_ADDRESS``, else a local instance started here);
            ignored when Ray is already initialised in this process.
        num_cpus: CPUs of a local instance (default: all).
        cpus_per_trial, gpus_per_trial: what Ray reserves for each trial.
        retries: submissions after a trial's first failure.
        ship_code: send the driver's ``snake_gym`` and ``baselines`` to the workers (``runtime_env``
            ``py_modules``), for nodes that do not have this version installed.
        runtime_env: more of Ray's ``runtime_env`` (``{"pip": [...]}``, ``{"env_vars": {...}}``).
        restart: discard the trials ``out`` holds first.
        meta: what to record of the sweep in ``summary.json`` (the command line).
        log: where the progress lines go (default: stderr, above the progress bar).

    Raises:
        SweepError: no trials, repeated trials, an unknown backend, stored trials of other code, or Ray
            missing.
        KeyboardInterrupt: interrupted (Ctrl-C); what finished is kept, and the same call resumes.
    """
    from tqdm import tqdm

    if not trials:
        raise SweepError("a sweep needs at least one trial")
    ids = [trial_id(c) for c in trials]
    if len(set(ids)) != len(ids):
        raise SweepError("the sweep repeats a trial (same configuration twice)")
    if backend not in ("ray", "serial"):
        raise SweepError(f"backend must be 'ray' or 'serial', got {backend!r}")
    if retries < 0 or cpus_per_trial < 1 or gpus_per_trial < 0:
        raise SweepError("retries and gpus_per_trial must be >= 0, cpus_per_trial >= 1")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(out)
    if restart:
        store.clear()
    code = code_digest()
    entries, todo = {}, []
    stale = []
    for tid, config in zip(ids, trials):
        entry = store.load(tid)
        if entry is not None and entry.get("status") == "done":
            if entry.get("code") != code:
                stale.append(tid)
            entries[tid] = entry
        else:
            todo.append((tid, config))
    if stale:
        raise SweepError(f"{len(stale)} finished trial(s) in {store.trials_dir} ran other code than this "
                         f"(e.g. {stale[0]}); pass restart=True (--restart) to discard them and run again")
    skipped = list(entries)
    def say(line: str) -> None:
        if log is not None:
            return log(line)
        tqdm.write(line, file=sys.stderr)
        sys.stderr.flush()  # a log file sees each line as it happens

    if skipped:
        say(f"resuming: {len(skipped)} of {len(trials)} trials already finished in {store.trials_dir}")
    ran, failed = [], []
    wall = time.perf_counter()
    report_meta = {**(meta or {}), "backend": backend, "cpus_per_trial": cpus_per_trial,
                   "gpus_per_trial": gpus_per_trial, "retries": retries, "code": code, "commit": commit(),
                   "stack": stack()}
    if todo:
        if backend == "ray":
            env = dict(runtime_env or {})
            if ship_code:
                import baselines
                import snake_gym

                env["py_modules"] = [*env.get("py_modules", []), str(Path(snake_gym.__file__).parent),
                                     str(Path(baselines.__file__).parent)]
            runner = _Ray(cpus_per_trial, gpus_per_trial, address, num_cpus, env or None)
        else:
            runner = _Serial(cpus_per_trial, gpus_per_trial)
        say(f"running {len(todo)} trial(s) {runner.describe()}")
        errors = {tid: [] for tid, _ in todo}
        configs = dict(todo)
        bar = tqdm(total=len(todo), unit="trial", file=sys.stderr, disable=None if progress else True,
                   desc="trials", dynamic_ncols=True)
        try:
            for tid, config in todo:
                runner.submit((tid, 1), config, 1)
            while True:
                finished = runner.wait()
                if not finished and not runner.running():
                    break
                for (tid, attempt), result, error in finished:
                    if error is None:
                        entry = store.save(tid, configs[tid], "done", attempt, errors[tid], result)
                        entries[tid] = entry
                        ran.append(tid)
                        bar.update(1)
                        mark = "" if entry["code"] == code else " (its worker ran other code than the driver!)"
                        say(f"done {tid}: {_headline(entry)}, attempt {attempt}, {entry['wall_s']:.0f} s on "
                            f"{entry['host']}{mark}")
                    else:
                        errors[tid].append({"attempt": attempt, "error": error})
                        if attempt <= retries:
                            say(f"failed {tid} (attempt {attempt}), retrying: {error.splitlines()[0]}")
                            runner.submit((tid, attempt + 1), configs[tid], attempt + 1)
                        else:
                            entries[tid] = store.save(tid, configs[tid], "failed", attempt, errors[tid], None)
                            failed.append(tid)
                            bar.update(1)
                            say(f"FAILED {tid} after {attempt} attempt(s): {error.splitlines()[0]}")
                    bar.set_postfix(running=runner.running(), failed=len(failed), refresh=False)
        except BaseException:
            bar.close()
            runner.close(cancel=True)
            if entries:  # the tables of what finished, marked as partial (the trials themselves are kept)
                write_report(out, trials, _result(ids, entries, ran, skipped, failed, wall), report_meta)
            raise
        bar.close()
        runner.close()
    result = _result(ids, entries, ran, skipped, failed, wall)
    write_report(out, trials, result, report_meta)
    return result


def _result(ids, entries, ran, skipped, failed, wall) -> dict:
    return {"entries": {tid: entries[tid] for tid in ids if tid in entries}, "ran": ran, "skipped": skipped,
            "failed": failed, "wall_s": round(time.perf_counter() - wall, 1)}


def _headline(entry: dict) -> str:
    records = entry.get("records") or []
    if not records:
        return "no episodes"
    ret = sum(r["episode_return"] for r in records) / len(records)
    success = sum(bool(r["success"]) for r in records) / len(records)
    return f"mean return {ret:.1f}, success {success:.0%} over {len(records)} episodes"


# ---------------------------------------------------------------------------------------------- the report
#: The columns of ``trials.csv``.
TRIAL_COLUMNS = ["trial", "kind", "status", "attempts", "task", "policy", "algo", "seed", "steps", "overrides",
                 "phase_reference", "rho_a", "rho_phi", "episodes", "mean_return", "success_rate", "wall_s", "host",
                 "error"]
def _trial_row(entry: dict) -> dict:
    c = entry["config"]
    records = entry.get("records") or []
    n = len(records)
    return {"trial": entry["id"], "kind": c["kind"], "status": entry["status"], "attempts": entry["attempts"],
            "task": c["env_id"].split("/")[-1], "policy": policy_label(c) if c["kind"] in ("train", "baseline") else "",
            "algo": c.get("algo", ""), "seed": c.get("seed", ""),
            "steps": c.get("steps", ""), "overrides": json.dumps(c.get("overrides") or {}, sort_keys=True)
            if c["kind"] == "train" else "",
            "phase_reference": c.get("phase_reference", ""), "rho_a": c.get("rho_a", ""),
            "rho_phi": c.get("rho_phi", ""), "episodes": n,
            "mean_return": sum(r["episode_return"] for r in records) / n if n else math.nan,
            "success_rate": sum(bool(r["success"]) for r in records) / n if n else math.nan,
            "wall_s": entry.get("wall_s", ""), "host": entry.get("host", ""),
            "error": (entry["errors"][-1]["error"].splitlines()[0] if entry.get("errors") and entry["status"] != "done"
                      else "")}


def write_report(out, trials: list[dict], result: dict, meta: dict) -> list[str]:
    """The merged files of a sweep (module docstring) from its stored entries; returns the names written."""
    import csv

    from snake_gym.atomic_files import open_replacing
    from snake_gym.evaluation import EpisodeResult, Task, evaluation_seeds, summarize
    from snake_gym.report import bar_plot, markdown_tables, write_files

    out = Path(out)
    entries = result["entries"]
    ids = [trial_id(c) for c in trials]
    rows = [_trial_row(entries[tid]) for tid in ids if tid in entries]
    written = []
    with open_replacing(out / "trials.csv", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=TRIAL_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    written.append("trials.csv")
    not_run = len(trials) - len(rows)
    lines = [f"# Sweep{' (partial: interrupted, or trials not run yet)' if not_run else ''}\n\n"
             f"{len(trials)} trials: {sum(r['status'] == 'done' for r in rows)} finished, "
             f"{sum(r['status'] == 'failed' for r in rows)} failed after retries, "
             f"{not_run} not run; {len(result['ran'])} run in this call "
             f"({result['wall_s']:.0f} s), {len(result['skipped'])} finished before it.\n"]
    if meta.get("command"):
        lines.insert(1, f"`{meta['command']}`\n")
    # Baselines and training trials: a policy per baseline and per (algorithm, overrides), a trained
    # policy's cells pooling every seed's episodes.
    policy_entries = [entries[t] for t in ids if t in entries and entries[t]["config"]["kind"] in ("baseline", "train")
                     and entries[t]["status"] == "done"]
    summary, names, tasks = {}, [], []
    if policy_entries:
        by_task = {}
        for e in policy_entries:
            by_task.setdefault(e["config"]["env_id"], None)
            name = policy_label(e["config"])
            if name not in names:
                names.append(name)
        tasks = [Task(env_id.split("/")[-1], env_id) for env_id in by_task]
        results, extra = [], {"trial": [], "training_seed": []}
        for e in policy_entries:
            for rec in e["records"]:
                results.append(EpisodeResult(policy_label(e["config"]), e["config"]["env_id"].split("/")[-1],
                                             _record_from_json(rec)))
                extra["trial"].append(e["id"])
                extra["training_seed"].append(e["config"].get("seed", ""))
        summary = {name: {task.name: summarize([r.record for r in results if r.policy == name
                                                and r.task == task.name]) for task in tasks} for name in names}
        seeds_per = {}
        for e in policy_entries:
            if e["config"]["kind"] == "train":
                seeds_per.setdefault(policy_label(e["config"]), set()).add(e["config"]["seed"])
        n_eval = max(e["config"]["eval_episodes"] for e in policy_entries)
        episodes = (f"the evaluation episodes (seeds {evaluation_seeds(1)[0]}-{evaluation_seeds(n_eval)[-1]}), "
                    "a trained policy's pooled over its training seeds")
        lines.append("\n## Policies\n\n" + ("Training seeds per trained policy: " + "; ".join(
            f"{n}: {sorted(s)}" for n, s in seeds_per.items()) + ".\n\n" if seeds_per else "")
            + markdown_tables(summary, names, tasks, n_eval, episodes=episodes))
        trial_meta = {e["id"]: {"config": {k: v for k, v in e["config"].items() if k != "hp"},
                                "hyperparams": e["config"].get("hp"), "status": e["status"],
                                "attempts": e["attempts"], "wall_s": e.get("wall_s"), "host": e.get("host"),
                                "model": e.get("model")} for e in policy_entries}
        write_files(out, results, summary, names, tasks, {**meta, "trials": trial_meta}, extra=extra)
        written += ["summary.csv", "summary.json", "episodes.csv"]
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        bar_plot(plt, summary, names, tasks, out / "bars.png")
        written.append("bars.png")
    grid_entries = [entries[t] for t in ids if t in entries and entries[t]["config"]["kind"] == "fixed_rho"
                    and entries[t]["status"] == "done"]
    if grid_entries:
        tuned = fixed_offsets_record(grid_entries, meta)
        write_text(out / "fixed_offsets.json", json.dumps(tuned, indent=1) + "\n")
        written.append("fixed_offsets.json")
        seeds = tuned["seeds"]
        lines.append("\n## Fixed-offset grid\n\nMean return and success rate on the tuning "
                     + (f"seeds {seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else f"seed {seeds[0]}")
                     + ", the ten best points by return per task "
                     "(all of them in `trials.csv` and `fixed_offsets.json`).\n")
        for task, rec in tuned["tasks"].items():
            lines.append(f"\n### {task.split('/')[-1]}\n\nbest by return: {_point(rec['best'])}; most successful: "
                         f"{_point(rec['most_successful'])}\n\n| phase reference | rho_A (rad) | rho_phi | mean return | "
                         "success % |\n|---|---|---|---|---|")
            for row in sorted(rec["grid"], key=lambda r: -r["mean_return"])[:10]:
                lines.append(f"| {row['phase_reference']} | {row['rho_a']:g} | {row['rho_phi']:g} | "
                             f"{row['mean_return']:.1f} | {100 * row['success_rate']:.0f} |")
    lines.append("\n## Trials\n\n| trial | status | attempts | wall (s) | host | mean return | success % |\n"
                 "|---|---|---|---|---|---|---|")
    for r in rows:
        lines.append(f"| {r['trial']} | {r['status']} | {r['attempts']} | {r['wall_s']} | {r['host']} | "
                     f"{r['mean_return']:.1f} | {100 * r['success_rate']:.0f} |".replace("nan", "-"))
    failures = [entries[t] for t in ids if t in entries and entries[t]["status"] == "failed"]
    if failures:
        lines.append("\n## Failed trials\n")
        for e in failures:
            lines.append(f"* {e['id']}, {e['attempts']} attempt(s); last error: "
                         f"`{e['errors'][-1]['error'].splitlines()[0]}`")
    write_text(out / "summary.md", "\n".join(lines) + "\n")
    written.insert(0, "summary.md")
    if not policy_entries:  # summary.json still records the sweep and its trials
        write_text(out / "summary.json", json.dumps({**meta, "trials": {r["trial"]: r for r in rows}}, indent=1,
                                                    allow_nan=True, default=str) + "\n")
        written.append("summary.json")
    return written


def _point(row: dict) -> str:
    return (f"{row['phase_reference']} rho_A = {row['rho_a']:g}, rho_phi = {row['rho_phi']:g} "
            f"({row['mean_return']:.1f}, {100 * row['success_rate']:.0f} %)")


def fixed_offsets_record(grid_entries: list[dict], meta: dict) -> dict:
    """The grid trials' results in the format of ``baselines/fixed_offsets.json``
    (``scripts/tune_fixed_offsets.py``): every point's returns and successes per task, and the winners by
    return and by success rate (the higher return breaking ties)."""
    tasks, seeds = {}, None
    for e in grid_entries:
        c = e["config"]
        returns = [r["episode_return"] for r in e["records"]]
        successes = [bool(r["success"]) for r in e["records"]]
        seeds = seeds or c["seeds"]
        tasks.setdefault(c["env_id"], []).append({
            "phase_reference": c["phase_reference"], "rho_a": c["rho_a"], "rho_phi": c["rho_phi"],
            "returns": returns, "mean_return": sum(returns) / len(returns), "successes": successes,
            "success_rate": sum(successes) / len(successes)})
    stacks = []  # the machines and versions the grid's trials ran on (several, on a mixed cluster)
    for e in grid_entries:
        if e.get("stack") and e["stack"] not in stacks:
            stacks.append(e["stack"])
    return {"command": meta.get("command", ""), "date": time.strftime("%Y-%m-%d"), "commit": commit(),
            "stack": stacks[0] if len(stacks) == 1 else stacks, "seeds": seeds,
            "grid": {"rho_a": sorted({e["config"]["rho_a"] for e in grid_entries}),
                     "rho_phi": {ref: sorted({e["config"]["rho_phi"] for e in grid_entries
                                              if e["config"]["phase_reference"] == ref})
                                 for ref in ("estimate", "command")
                                 if any(e["config"]["phase_reference"] == ref for e in grid_entries)}},
            "tasks": {task: {"best": max(rows, key=lambda r: r["mean_return"]),
                             "most_successful": max(rows, key=lambda r: (r["success_rate"], r["mean_return"])),
                             "grid": rows} for task, rows in tasks.items()}}


__all__ = ["InjectedFailure", "KINDS", "SweepError", "TRIAL_COLUMNS", "TrialStore", "baseline_policies",
           "baseline_trials", "code_digest", "fixed_offsets_record", "grid_trials", "policy_label", "run_sweep",
           "run_trial", "trial_id", "training_trials", "write_report"]
