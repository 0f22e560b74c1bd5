"""The trials of a sweep: their kinds (one registry), their configurations, names and labels, and running one."""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import socket
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from snake_gym.control_loop import PHASE_REFERENCES
from snake_gym.evaluation import code_digest
from snake_gym.provenance import stack


class SweepError(RuntimeError):
    """A sweep that cannot start (refused output folder, bad trials) or whose every trial failed."""


class InjectedFailure(RuntimeError):
    """Raised by a trial whose configuration has ``fail_attempts >= attempt`` (for testing the retries).

    ``crash_attempts >= attempt`` instead ends the worker's process outright (``os._exit``), as a crash or a
    lost node would: for testing that path on Ray (under ``backend="serial"`` it would end the driver, so it
    is refused there)."""


def _digest(obj, n: int = 8) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:n]


def trial_id(config: dict) -> str:
    """A trial's name: readable, and ending in a digest of its whole configuration, so that two trials with
    the same name ran the same thing."""
    task = config["env_id"].split("/")[-1].rsplit("-v", 1)[0]
    return f"{kind_of(config).head(config, task)}_{_digest(config)}"


def _env_id(task: str) -> str:
    import snake_gym

    env_id = task if "/" in task else f"SnakeGym/{task}"
    if env_id not in snake_gym.ENV_IDS:
        raise ValueError(f"unknown task {task!r}; the tasks are {sorted(snake_gym.ENV_IDS)}")
    return env_id


def _apply(hp: dict, key: str, value) -> dict:
    """``hp`` with ``key`` set: a hyperparameter, ``env_kwargs.NAME`` for an environment argument, or
    ``policy_kwargs.NAME`` for one of the policy's (where the entry's ``policy_kwargs`` is a dict of literals)."""
    hp = dict(hp)
    if key.startswith("env_kwargs."):
        hp["env_kwargs"] = {**(hp.get("env_kwargs") or {}), key.split(".", 1)[1]: value}
    elif key.startswith("policy_kwargs."):
        given = hp.get("policy_kwargs") or {}
        if not isinstance(given, dict):
            raise ValueError(f"{key}: the entry's policy_kwargs is text that names torch ({given!r}); override "
                             "policy_kwargs whole")
        hp["policy_kwargs"] = {**given, key.split(".", 1)[1]: value}
    elif key in ("n_timesteps",):
        raise ValueError("set the training steps with steps=, not an override of n_timesteps")
    else:
        hp[key] = value
    return hp


def training_trials(algos, tasks, seeds, steps: int, overrides: dict | None = None, conf=None,
                    eval_episodes: int = 10, eval_freq: int | None = None, n_envs: int | None = None,
                    eval_split: str = "evaluation") -> list[dict]:
    """The training trials of ``algos x tasks x seeds x`` every combination of ``overrides``.

    Args:
        algos: algorithm names (:data:`snake_gym.training.ALGOS`).
        tasks: task names (``PoleClimb-v2``) or ids.
        seeds: training seeds, 0-89.
        steps: environment steps per training.
        overrides: ``{key: [values]}``: each key a hyperparameter of the rl-zoo3 entry (``learning_rate``) or
            ``env_kwargs.NAME``; every combination of the values is a variant.
        conf: the rl-zoo3 YAML file, or ``{algo: file}`` (default, and for an algorithm the dict leaves out:
            ``snake_gym/hyperparams/<algo>.yml``); read here, on the driver, so the nodes need no files beyond the package.
        eval_episodes: evaluation episodes after training (the evaluation seeds 100000 up), or, with
            ``eval_split="validation"``, validation episodes of each of the family's validation parts.
        eval_split: ``"evaluation"`` (the task, on the evaluation seeds) or ``"validation"`` (the family's
            validation split, its poles and pipes apart, on the validation seeds 50000 up:
            :data:`snake_gym.comparison.validation.VALIDATION_TASKS`), the trial's figures for choosing
            (a screening's: issue 38), which read no evaluation seed.
        eval_freq: the training's own evaluations every this many steps (default: five in the run, for the
            learning curve).
        n_envs: vectorised environments per training (default: the entry's ``n_envs``).

    Raises:
        ValueError: an unknown algorithm or task, a seed outside 0-89, fewer than 1 step or episode, more than
            10 environments, or an override that is not a list of values.
    """
    from snake_gym.training import ALGOS, MAX_TRAINING_SEED, WORLDS_PER_SEED, default_hyperparams, load_hyperparams

    if steps < 1 or eval_episodes < 1:
        raise ValueError(f"steps and eval_episodes must be >= 1, got {steps!r}, {eval_episodes!r}")
    if n_envs is not None and not 1 <= n_envs <= WORLDS_PER_SEED:
        raise ValueError(f"n_envs must be in 1-{WORLDS_PER_SEED} (the worlds of training seed k are seeded 10*k+i, "
                         f"apart from seed k+1's), got {n_envs!r}")
    if eval_split not in ("evaluation", "validation"):
        raise ValueError(f"eval_split must be 'evaluation' or 'validation', got {eval_split!r}")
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
                                   "eval_freq": int(eval_freq or max(steps // 5, 1)), "n_envs": n_envs,
                                   # only where it is not the default: the earlier sweeps' ids stay theirs
                                   **({"eval_split": eval_split} if eval_split != "evaluation" else {})})
    return trials


def parse_hp(items) -> dict:
    """``scripts/sweep.py --hp``: ``["learning_rate=1e-4,3e-4", "env_kwargs.phase_reference=estimate"]`` ->
    ``{key: [values]}``, the ``overrides`` of :func:`training_trials` (values as Python literals, else words).

    Raises:
        ValueError: an item is not ``KEY=VALUE[,VALUE...]``.
    """
    from snake_gym.training import literal_or_word

    overrides = {}
    for item in items:
        key, sep, values = item.partition("=")
        if not sep or not key or not values:
            raise ValueError(f"--hp takes KEY=VALUE[,VALUE...], got {item!r}")
        overrides[key] = [literal_or_word(v) for v in _split(values)]
    return overrides


def parse_points(items):
    """``scripts/sweep.py --grid-points``: ``["estimate:0.1:0.05"]`` -> ``[("estimate", 0.1, 0.05)]``, the
    ``points`` of :func:`grid_trials`; None stays None (the whole grid).

    Raises:
        ValueError: an item is not ``REF:RHO_A:RHO_PHI``.
    """
    if items is None:
        return None
    points = []
    for item in items:
        parts = item.split(":")
        try:
            points.append((parts[0], float(parts[1]), float(parts[2])))
        except (IndexError, ValueError):
            raise ValueError(f"--grid-points takes REF:RHO_A:RHO_PHI, e.g. estimate:0.1:0.05, got {item!r}") from None
        if len(parts) != 3:
            raise ValueError(f"--grid-points takes REF:RHO_A:RHO_PHI, e.g. estimate:0.1:0.05, got {item!r}")
    return points


def _split(text: str) -> list[str]:
    """Split on the commas outside brackets and quotes (``[64, 64],[128, 128]`` is two values)."""
    parts, depth, quote, current = [], 0, None, ""
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[({":
            depth += 1
        elif ch in "])}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(current)
            current = ""
            continue
        current += ch
    return parts + [current]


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
        if ref not in PHASE_REFERENCES:
            raise ValueError(f"phase_reference must be one of {PHASE_REFERENCES}, got {ref!r}")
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
    (not its seed); ``""`` for a grid point, which is no policy of the tables."""
    return kind_of(config).label(config)


def _training_label(config: dict) -> str:
    from snake_gym.algorithms import class_name

    label = class_name(config["algo"])
    if config.get("overrides"):
        label += " " + " ".join(f"{k}={v}" for k, v in sorted(config["overrides"].items()))
    return label


# ---------------------------------------------------------------------------------------------- running one
#: A resumable training trial saves a checkpoint this many times in its run (every tenth of its steps).
RESUMABLE_CHECKPOINTS = 10


def run_trial(config: dict, attempt: int = 1, cpus: int = 1, gpus: float = 0, workdir=None) -> dict:
    """Run one trial where this is called (a Ray worker, or the driver) and return its result: the episode
    records, a training trial's model files (as bytes, to travel back to the driver) and metadata, the host,
    the wall time and the code digest.

    ``workdir``: a folder of this machine kept between calls (a store's ``partial/<id>``, :class:`TrialStore
    <snake_gym.sweep.store.TrialStore>`), where a training trial trains instead of in a temporary folder,
    with a checkpoint every tenth of its steps (the newest kept), and from whose newest checkpoint it goes on
    when it finds one (:func:`snake_gym.training.train`'s ``resume``): a trial cut short (the sitting ended,
    the machine went down) loses at most a tenth of its training.  Its wall time then counts the earlier
    sittings' training up to the checkpoint.  Other kinds ignore it.

    Raises:
        InjectedFailure: the configuration asks this attempt to fail (``fail_attempts``).
        ValueError: an unknown trial kind.
    """
    import snake_gym
    from snake_gym.evaluation import Task

    start = time.perf_counter()
    if config.get("fail_attempts", 0) >= attempt:
        raise InjectedFailure(f"attempt {attempt} of {trial_id(config)} fails on purpose "
                              f"(fail_attempts={config['fail_attempts']})")
    if config.get("crash_attempts", 0) >= attempt:
        os._exit(70)  # the worker's process ends here, without a word back (InjectedFailure's docstring)
    task = Task(config["env_id"].split("/")[-1], config["env_id"])

    result = {"host": socket.gethostname(), "pid": os.getpid(), "code": code_digest(), "stack": stack(),
              "package": str(Path(snake_gym.__file__).parent), "files": {}, "training": None}
    results = kind_of(config).run(config, task, result, cpus, gpus, workdir)
    result["records"] = [r.record for r in results]
    result["wall_s"] = round(time.perf_counter() - start + result.pop("earlier_s", 0.0), 2)
    return result


def finished_run(config: dict, run: Path) -> dict | None:
    """The metadata of a training that ``run`` holds whole (its ``metadata.json``, written last, of a run not
    interrupted, of the trial's steps or more, with its ``model.zip``): a trial stopped after its training
    (during its validation) goes on from there rather than from its last checkpoint, which for PPO precedes the
    last update."""
    try:
        meta = json.loads((run / "metadata.json").read_text())
    except (OSError, ValueError):
        return None
    whole = not meta.get("interrupted", True) and int(meta.get("steps", 0)) >= int(config["steps"])
    return meta if whole and (run / "model.zip").is_file() else None


def _resume_point(config: dict, run: Path) -> str | None:
    """``"latest"`` where ``run`` holds a checkpoint a training trial can go on from, else None (none, or an
    off-policy learner's without its replay buffer, which a committed store leaves out: that trial starts
    again, its old files removed)."""
    import shutil

    from snake_gym.algorithms import algorithm_class
    from snake_gym.training import TrainingError, latest_checkpoint

    try:
        checkpoint = latest_checkpoint(run)
    except TrainingError:
        return None
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

    buffer = checkpoint.with_name(checkpoint.name.replace("rl_model_", "rl_model_replay_buffer_").replace(".zip", ".pkl"))
    if issubclass(algorithm_class(config["algo"]), OffPolicyAlgorithm) and not buffer.is_file():
        print(f"{trial_id(config)}: {checkpoint.name} has no replay buffer beside it; starting again", flush=True)
        shutil.rmtree(run)
        return None
    return "latest"


def _run_training(config: dict, task, result: dict, cpus: int, gpus: float, workdir=None) -> list:
    """Train (in ``workdir``, resumably, where given: :func:`run_trial`), then evaluate the final model on the
    evaluation seeds (or the validation split's parts on the validation seeds, with their figures in
    ``result["validation"]``); the model's files go into ``result``."""
    import contextlib

    from snake_gym.evaluation import evaluate, evaluation_seeds, validation_seeds
    from snake_gym.learned import LearnedPolicy
    from snake_gym.training import SHIPPED_FILES, train

    if workdir is None:
        place = tempfile.TemporaryDirectory(prefix="snake_gym_trial_")
    else:
        Path(workdir).mkdir(parents=True, exist_ok=True)
        place = contextlib.nullcontext(str(workdir))
    with place as folder:
        run = Path(folder) / ("run" if workdir is not None else "")
        meta = finished_run(config, run) if workdir is not None else None
        if meta is not None:  # trained whole before (stopped during its validation): its training's time counts
            result["earlier_s"] = float(meta["wall_s"])
        else:
            resume = _resume_point(config, run) if workdir is not None else None
            every = max(config["steps"] // RESUMABLE_CHECKPOINTS, 1) if workdir is not None else config["steps"]
            meta = train(config["env_id"], config["algo"], config["hp"], run, total_steps=config["steps"],
                         seed=config["seed"], n_envs=config.get("n_envs"),
                         vec_env="thread", num_threads=max(int(cpus), 1), eval_freq=config["eval_freq"],
                         checkpoint_freq=every, command=f"snake_gym.sweep trial {trial_id(config)}",
                         conf_name=config.get("conf"), progress=False, device="cuda" if gpus else "cpu",
                         resume=resume, keep_checkpoints=1 if workdir is not None else None)
            if meta["interrupted"]:  # Ctrl-C reached the training: not a result, and not a failure either
                raise KeyboardInterrupt(f"{trial_id(config)} interrupted at {meta['steps']} steps")
            if resume is not None:  # the earlier sittings' training, up to the checkpoint, counts in its time
                result["earlier_s"] = float(meta["earlier_wall_s"])
        policy = LearnedPolicy(run)
        if config.get("eval_split", "evaluation") == "validation":
            from snake_gym.comparison.validation import VALIDATION_TASKS, run_scores

            # on the trial's cores, as its training was (the same episodes on any number of threads)
            results = evaluate({"trained": policy}, [t for t, _ in VALIDATION_TASKS.values()],
                               validation_seeds(config["eval_episodes"]), n_threads=max(int(cpus), 1))
            by_cell: dict = {}
            for r in results:
                by_cell.setdefault((r.policy, r.task), []).append(r.record)
            result["validation"] = run_scores(by_cell, "trained")
            result["record_tasks"] = [r.task for r in results]  # the part each record played
        else:
            results = evaluate({"trained": policy}, [task], evaluation_seeds(config["eval_episodes"]),
                               n_threads=max(int(cpus), 1))
        result["files"] = {name: (run / name).read_bytes() for name in SHIPPED_FILES if (run / name).is_file()}
        result["training"] = meta
    return results


def _run_grid_point(config: dict, task, result: dict, cpus: int, gpus: float, workdir=None) -> list:
    """A fixed-offset grid point on the tuning seeds."""
    from baselines import FixedOffsets
    from snake_gym.evaluation import evaluate

    policy = FixedOffsets(config["rho_a"], config["rho_phi"], phase_reference=config["phase_reference"])
    return evaluate({"grid": policy}, [task], config["seeds"])


def _run_baseline(config: dict, task, result: dict, cpus: int, gpus: float, workdir=None) -> list:
    """A named baseline on the evaluation seeds."""
    from snake_gym.evaluation import evaluate, evaluation_seeds

    return evaluate({config["policy"]: baseline_policies()[config["policy"]]}, [task],
                    evaluation_seeds(config["eval_episodes"]))


@dataclass(frozen=True)
class TrialKind:
    """What a kind of trial is: how its name begins (``head(config, task)``), the policy it belongs to in the
    tables (``label``; ``""`` for none), how it runs (``run(config, task, result, cpus, gpus, workdir)``, the
    evaluation's results; it may add files and metadata to ``result``), and its own columns of
    ``trials.csv`` (``row(config)``).  ``policy``: its episodes are a policy's cells in the tables (the grid's
    go to ``fixed_offsets.json`` instead)."""

    name: str
    head: Callable[[dict, str], str]
    label: Callable[[dict], str]
    run: Callable
    policy: bool
    row: Callable[[dict], dict]


#: The trial kinds, by the ``kind`` of their configuration.
TRIAL_KINDS = {kind.name: kind for kind in (
    TrialKind("train", lambda c, task: f"{c['algo']}_{task}_seed{c['seed']}", _training_label, _run_training, True,
              lambda c: {"algo": c["algo"], "seed": c["seed"], "steps": c["steps"],
                         "overrides": json.dumps(c.get("overrides") or {}, sort_keys=True)}),
    TrialKind("fixed_rho", lambda c, task: f"rho_{task}_{c['phase_reference']}_{c['rho_a']:g}_{c['rho_phi']:g}",
              lambda c: "", _run_grid_point, False,
              lambda c: {"phase_reference": c["phase_reference"], "rho_a": c["rho_a"], "rho_phi": c["rho_phi"]}),
    TrialKind("baseline", lambda c, task: f"base_{task}_{''.join(ch if ch.isalnum() else '-' for ch in c['policy'])}",
              lambda c: c["policy"], _run_baseline, True, lambda c: {}),
)}
KINDS = tuple(TRIAL_KINDS)


def kind_of(config: dict) -> TrialKind:
    """The kind of a trial's configuration.

    Raises:
        ValueError: an unknown kind.
    """
    kind = TRIAL_KINDS.get(config.get("kind"))
    if kind is None:
        raise ValueError(f"unknown trial kind {config.get('kind')!r}; the kinds are {KINDS}")
    return kind
