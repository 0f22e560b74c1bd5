"""Running policies on tasks: one episode loop for every script and test, what an episode is scored by, and
an evaluation over policies x tasks x seeds spread over the cores, summarised with bootstrap confidence
intervals.

* :func:`run_episode` resets an environment with a seed, asks the policy for actions with stable-baselines3's
  ``predict(observation, deterministic=True)`` (a learned model and a :mod:`baselines` policy alike) until the
  episode ends, and returns an :class:`EpisodeRecord`.  Every figure in the record comes from the
  environment's ``info`` (simulator truth and the reward's terms), in SI units.
* :func:`evaluate` runs every (policy, task, seed) episode, in worker processes when asked, and returns the
  records in a fixed order: the physics is deterministic, so one worker and several give the same records.
* :class:`EpisodeJournal` keeps finished episodes in an append-only file as they come in, so that an
  evaluation that is interrupted (Ctrl-C, a killed process, a lost machine) resumes where it stopped: pass
  ``journal=`` to :func:`evaluate` and run it again with the same journal.
* :func:`summarize` turns a cell's records into a mean (and an interquartile mean) with a 95 % bootstrap
  confidence interval per metric (:func:`scipy.stats.bootstrap`, percentile method, seeded).

Seeds: evaluation seeds are ``EVALUATION_SEED_START + i`` (:func:`evaluation_seeds`), which only the final
tables read; validation seeds ``VALIDATION_SEED_START + i`` (:func:`validation_seeds`), which every choice reads
(a checkpoint, hyperparameters, the run that ships); both disjoint from the seeds tuning and the selections
use (``TUNING_SEED_START`` up to below 50000, :mod:`scripts/tune_fixed_offsets.py`,
:func:`baselines.selection.selection_seeds`) and from any training seed below ``TUNING_SEED_START``.
"""

from __future__ import annotations

import hashlib
import math
import multiprocessing
import os
import pickle
import sys
import threading
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from snake_gym.envs.reward import REWARD_TERMS


@dataclass(frozen=True, eq=False)
class EpisodeRecord:
    """One episode (SI units).

    Attributes:
        seed: the reset seed.
        episode_return: sum of the rewards.
        steps: control steps taken.
        duration_s: simulated time at the end.
        success: ``info["is_success"]`` at the end; fell: the episode ended in a fall.
        climbed_m: net rise of the centre of mass; climb_speed_m_s: ``climbed_m / duration_s``.
        time_to_success_s: first time ``is_success`` was set (NaN if never).
        motor_energy_n2m2s: sum over the episode of the squared motor torques times the step (the reward's
            copper-loss proxy, N^2 m^2 s); per_metre: that over ``climbed_m`` (NaN unless it climbed).
        peak_motor_torque_nm: largest motor torque of any joint.
        saturated_s: time-integral of the fraction of servos saturated (s; the torque term's measure).
        peak_hold_force_n, peak_hold_torque_nm: the largest force and torque the hand supplied (0 unheld).
        peak_grip_slip_m, peak_grip_twist_rad: the largest slip along and turn about the module's axis in a
            person's grip.
        climbed_after_release_m: rise of the centre of mass from the last release of a hold to the end (NaN if
            the robot was never held).
        reward_terms: each reward term summed over the episode.
        trace: with ``run_episode(..., trace=True)``, per-step arrays (:data:`TRACE_FIELDS`); else None.  Not
            compared: two records of the same episode are equal with or without it.
    """

    seed: int
    episode_return: float
    steps: int
    duration_s: float
    success: bool
    fell: bool
    climbed_m: float
    climb_speed_m_s: float
    time_to_success_s: float
    motor_energy_n2m2s: float
    motor_energy_per_metre: float
    peak_motor_torque_nm: float
    saturated_s: float
    peak_hold_force_n: float
    peak_hold_torque_nm: float
    peak_grip_slip_m: float
    peak_grip_twist_rad: float
    climbed_after_release_m: float
    reward_terms: dict
    trace: dict | None = field(default=None, compare=False, repr=False)

    def __eq__(self, other) -> bool:
        """Field by field, NaN equal to NaN (an episode that never succeeded has a NaN time to success, in
        every run of it); the trace is not compared."""
        if not isinstance(other, EpisodeRecord):
            return NotImplemented
        for f in self.__dataclass_fields__.values():
            if not f.compare:
                continue
            a, b = getattr(self, f.name), getattr(other, f.name)
            if a != b and not (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)):
                return False
        return True

    __hash__ = None


#: Evaluation seeds start here; validation seeds at VALIDATION_SEED_START; tuning and selection seeds at
#: TUNING_SEED_START; training seeds lie below that.
EVALUATION_SEED_START = 100_000
VALIDATION_SEED_START = 50_000
TUNING_SEED_START = 1000
#: What a trace records per step: time (s), estimated and commanded gait ``(phi, A, nu)``, centre-of-mass height
#: (m), the force the hand supplies (N), and whether it holds.
TRACE_FIELDS = ("time", "alpha_est", "alpha_cmd", "com_height", "holding_force", "held")


def evaluation_seeds(n: int, start: int = 0) -> list[int]:
    """The ``n`` evaluation seeds from index ``start``: ``EVALUATION_SEED_START + start + i``."""
    if n < 1 or start < 0:
        raise ValueError(f"need n >= 1 seeds from an index >= 0, got n={n!r}, start={start!r}")
    return [EVALUATION_SEED_START + start + i for i in range(n)]


def validation_seeds(n: int, start: int = 0) -> list[int]:
    """The ``n`` validation seeds from index ``start``: ``VALIDATION_SEED_START + start + i`` (below the
    evaluation seeds for any ``start + n <= 50000``)."""
    if n < 1 or start < 0 or start + n > EVALUATION_SEED_START - VALIDATION_SEED_START:
        raise ValueError(f"need n >= 1 seeds from an index >= 0, below the evaluation seeds; got n={n!r}, "
                         f"start={start!r}")
    return [VALIDATION_SEED_START + start + i for i in range(n)]


#: ``episode_start`` at an episode's first step and at the others (read-only: a policy must not change them).
_FIRST, _LATER = np.ones(1, dtype=bool), np.zeros(1, dtype=bool)
_FIRST.flags.writeable = _LATER.flags.writeable = False


def run_episode(env, policy, seed: int, options: dict | None = None, max_steps: int = 1_000_000,
                trace: bool = False, on_step=None) -> EpisodeRecord:
    """Run ``policy`` on ``env`` (a Gymnasium env of the snake_gym interface) for one episode from ``seed``;
    ``trace=True`` also records the per-step arrays of :data:`TRACE_FIELDS` (for plots like the paper's Fig. 5
    and 6), and ``on_step(obs, reward, terminated, truncated, info)`` is called after every step (for a caller
    that wants more than the record).  A policy with memory (a recurrent model, stacked frames:
    :mod:`snake_gym.learned`) gets back the ``state`` it returned, and ``episode_start`` True at the first step
    only, as stable-baselines3's ``evaluate_policy`` passes them.

    Raises:
        ValueError: ``max_steps`` reached before the episode ended (a runaway loop, not a result).
    """
    obs, info = env.reset(seed=seed, options=options)
    loop = env.unwrapped.loop
    series = {name: [] for name in TRACE_FIELDS} if trace else None
    if trace:
        _record(series, info, loop)
    ret, steps, first_success, energy, saturated = 0.0, 0, math.nan, 0.0, 0.0
    terms = dict.fromkeys(REWARD_TERMS, 0.0)
    peak_torque = peak_force = peak_hold_torque = peak_slip = peak_twist = 0.0
    was_held, released_at_m = bool(info["held"]), math.nan
    state, episode_start = None, _FIRST  # a policy's memory, carried as SB3's evaluation does
    while True:
        action, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=True)
        episode_start = _LATER
        obs, reward, terminated, truncated, info = env.step(action)
        ret += reward
        steps += 1
        if on_step is not None:
            on_step(obs, reward, terminated, truncated, info)
        if trace:
            _record(series, info, loop)
        for name in REWARD_TERMS:
            terms[name] += info[name]
        energy += info["motor_energy"]  # the physical quantities, not the reward's terms over their weights
        saturated += info["servo_saturation"]
        peak_torque = max(peak_torque, info["max_motor_torque"])
        peak_force = max(peak_force, info["holding_force"])
        peak_hold_torque = max(peak_hold_torque, info["holding_torque"])
        peak_slip = max(peak_slip, abs(info["hold_slip"]))
        peak_twist = max(peak_twist, abs(info["hold_twist"]))
        if was_held and not info["held"]:
            released_at_m = float(info["com_height"])
        was_held = bool(info["held"])
        if info["is_success"] and math.isnan(first_success):
            first_success = info["time"]
        if terminated or truncated:
            break
        if steps >= max_steps:
            raise ValueError(f"the episode did not end within max_steps = {max_steps}")
    climbed, duration = float(info["climb_height"]), float(info["time"])
    return EpisodeRecord(
        seed=int(seed), episode_return=float(ret), steps=steps, duration_s=duration,
        success=bool(info["is_success"]), fell=bool(info["fell"]), climbed_m=climbed,
        climb_speed_m_s=climbed / duration if duration > 0 else math.nan, time_to_success_s=first_success,
        motor_energy_n2m2s=energy, motor_energy_per_metre=energy / climbed if climbed > 0 else math.nan,
        peak_motor_torque_nm=float(peak_torque), saturated_s=saturated, peak_hold_force_n=float(peak_force),
        peak_hold_torque_nm=float(peak_hold_torque), peak_grip_slip_m=float(peak_slip),
        peak_grip_twist_rad=float(peak_twist),
        climbed_after_release_m=float(info["com_height"]) - released_at_m, reward_terms={k: float(v) for k, v in terms.items()},
        trace={k: np.asarray(v) for k, v in series.items()} if trace else None,
    )


def _record(series: dict, info: dict, loop) -> None:
    series["time"].append(info["time"])
    series["alpha_est"].append(loop.estimate.alpha)
    series["alpha_cmd"].append(info["alpha_cmd"])
    series["com_height"].append(info["com_height"])
    series["holding_force"].append(info["holding_force"])
    series["held"].append(info["held"])


def mean_record(records) -> dict:
    """Means of the numeric fields over ``records`` (NaN-aware), and the counts of successes and falls."""
    out = {}
    for name in EpisodeRecord.__dataclass_fields__:
        values = [getattr(r, name) for r in records]
        if name == "reward_terms":
            out[name] = {k: float(np.mean([v[k] for v in values])) for k in values[0]}
        elif name in ("success", "fell"):
            out[name] = int(sum(values))
        elif name not in ("seed", "trace"):
            finite = [v for v in values if not math.isnan(v)]
            out[name] = float(np.mean(finite)) if finite else math.nan
    out["episodes"] = len(records)
    return out


# ---------------------------------------------------------------------------------------------- evaluation
@dataclass(frozen=True)
class Task:
    """A task to evaluate on: a registered id and the arguments it is built with, under a display name."""

    name: str
    env_id: str
    kwargs: dict = field(default_factory=dict)


@dataclass(frozen=True)
class EpisodeResult:
    """One evaluated episode: which policy, which task, and its record."""

    policy: str
    task: str
    record: EpisodeRecord


def make_env(task: Task, policy, **extra):
    """``gym.make(task.env_id, ...)`` with the task's arguments and the policy's ``env_kwargs`` (a policy
    without them takes the task's defaults).

    Raises:
        ValueError: the task and the policy set the same argument to different values.
    """
    import gymnasium as gym

    kwargs = dict(task.kwargs)
    for key, value in dict(getattr(policy, "env_kwargs", {}) or {}).items():
        if key in kwargs and kwargs[key] != value:
            raise ValueError(f"task {task.name!r} sets {key}={kwargs[key]!r} but the policy needs {value!r}")
        kwargs[key] = value
    return gym.make(task.env_id, **kwargs, **extra)


def resolve_policy(entry, task: Task):
    """A policy for ``task`` from an :func:`evaluate` entry: the entry itself if it has ``predict``, else
    ``entry(task.env_id)`` (a factory, such as :func:`baselines.best_fixed_offsets`, which picks per task)."""
    if hasattr(entry, "predict") and not isinstance(entry, type):
        return entry
    if callable(entry):
        policy = entry(task.env_id)
        if not hasattr(policy, "predict"):
            raise ValueError(f"the policy factory {entry!r} returned {policy!r}, which has no predict()")
        return policy
    raise ValueError(f"a policy must have predict() or be a factory task_id -> policy, got {entry!r}")


_WORKER: dict = {}


def _init_worker(policies: dict, in_pool: bool = False) -> None:
    _WORKER.clear()
    _WORKER["policies"], _WORKER["envs"], _WORKER["in_pool"] = policies, {}, in_pool


#: The caller's torch threads while episodes run in this process on one (:func:`_one_torch_thread`).
_TORCH_CALLER: list[int] = []
_TORCH_LOCK = threading.Lock()


def _one_torch_thread() -> None:
    """Give torch one thread, if it is loaded, keeping the caller's setting the first time (for
    :func:`_restore_torch_threads`): a learned policy acts on one observation a step, where torch's intra-op
    threads only wait for each other.  Called before the episodes and again as each cell's policy is made (a
    policy factory may load torch only then)."""
    torch = sys.modules.get("torch")
    if torch is None:
        return
    with _TORCH_LOCK:
        threads = torch.get_num_threads()
        if threads != 1:
            if not _TORCH_CALLER:
                _TORCH_CALLER.append(threads)
            torch.set_num_threads(1)


def _restore_torch_threads() -> None:
    """The caller's torch threads back, if :func:`_one_torch_thread` changed them."""
    with _TORCH_LOCK:
        torch = sys.modules.get("torch")
        if torch is not None and _TORCH_CALLER:
            torch.set_num_threads(_TORCH_CALLER.pop())
        _TORCH_CALLER.clear()


def _run_job(job, worker: dict | None = None) -> EpisodeResult:
    """One episode, on the worker's environment for its cell (``worker``: a thread's own state; by default the
    process's)."""
    worker = _WORKER if worker is None else worker
    policy_name, task, seed, trace = job
    envs = worker["envs"]
    key = (policy_name, task.name)
    if key not in envs:  # one env per cell and worker, reused for its seeds
        policy = resolve_policy(worker["policies"][policy_name], task)
        envs[key] = (policy, make_env(task, policy))
        _one_torch_thread()  # a learned policy: one torch thread per episode runner (a pool's workers keep it)
    policy, env = envs[key]
    return EpisodeResult(policy_name, task.name, run_episode(env, policy, seed, trace=trace))


def _run_on_threads(policies: dict, jobs: list, order: list, n_threads: int, record) -> None:
    """Run ``jobs[i]`` for ``i`` in ``order`` on ``n_threads`` threads of this process, each with its own copy
    of the policies (as a worker process has) and its own environments; ``record(i, result)`` in this thread.
    MuJoCo lets go of the GIL while it steps, so one thread's physics runs beside another's Python."""
    import copy

    local = threading.local()
    states: list[dict] = []
    lock = threading.Lock()

    def run(i: int) -> EpisodeResult:
        state = getattr(local, "state", None)
        if state is None:
            with lock:  # the copies one at a time: a policy need not copy safely beside another copy
                state = local.state = {"policies": copy.deepcopy(policies), "envs": {}, "in_pool": False}
                states.append(state)
        return _run_job(jobs[i], state)

    _one_torch_thread()  # the cores run the episodes
    pool = ThreadPoolExecutor(max_workers=n_threads, thread_name_prefix="snake_gym-episode")
    try:
        try:
            futures = {pool.submit(run, i): i for i in order}
            for future in as_completed(futures):
                record(futures[future], future.result())
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
            _restore_torch_threads()
    finally:
        for state in states:
            for _, env in state["envs"].values():
                env.close()


def code_digest() -> str:
    """A digest of the ``snake_gym`` and ``baselines`` sources (``.py`` and ``.json``) as imported here: what an
    evaluation's or a sweep trial's results depend on besides their configuration (the resume journals'
    fingerprint, :mod:`snake_gym.sweep`'s stale-trial check); :func:`snake_gym.provenance.files_digest` of them,
    named from the folder that holds both packages."""
    import baselines
    import snake_gym
    from snake_gym.provenance import files_digest

    roots = [Path(package.__file__).parent for package in (snake_gym, baselines)]
    files = [path for root in roots for path in root.rglob("*")
             if path.suffix in (".py", ".json") and path.is_file() and "__pycache__" not in path.parts]
    return files_digest(files, roots[0].parent)


class EpisodeJournal:
    """An append-only file of finished :class:`EpisodeResult` entries, keyed by ``(policy, task, seed,
    trace)``, that survives the process being killed at any moment.

    Each entry is written as one frame (an 8-byte length, the first 8 bytes of its SHA-256, the pickled entry),
    flushed and synced to disk before :func:`evaluate` counts the episode as done.  On opening, the frames are
    read back up to the first incomplete or corrupt one (a kill in the middle of a write), and the file is cut
    there, so at most the episode being written is lost, and it is run again.  The first frame is a
    ``fingerprint`` (any picklable value: what the results depend on, such as the policies, tasks, seeds and
    code); a journal with another fingerprint is refused rather than mixed with.

    Raises:
        ValueError: the file exists with another fingerprint, or is not a journal.
    """

    _MAGIC = b"snake_gym.journal.1\n"

    def __init__(self, path, fingerprint):
        self.path = Path(path)
        self.fingerprint = fingerprint
        self.entries: dict[tuple, EpisodeResult] = {}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        good = 0
        if self.path.exists() and self.path.stat().st_size > 0:
            frames, good = self._parse(self.path)
            if frames and frames[0] != ("fingerprint", fingerprint):
                raise ValueError(f"{self.path} was written by another evaluation (other policies, tasks, seeds "
                                 "or code); delete it to start afresh")
            self.entries = {key: result for _, key, result in frames[1:]}
            if not frames:  # killed while writing the header: start the file again
                good = 0
        self._file = open(self.path, "r+b" if good else "wb")
        if good:
            self._file.truncate(good)  # a torn last frame
            self._file.seek(good)
        else:
            self._file.write(self._MAGIC)
            self._write(("fingerprint", fingerprint))

    @classmethod
    def read(cls, path) -> tuple[object, dict]:
        """``(fingerprint, entries)`` of a journal, read without opening it for writing (safe while another
        process appends to it; a torn last entry is skipped).

        Raises:
            ValueError: the file is not a journal.
        """
        frames, _ = cls._parse(path)
        if not frames:
            return None, {}
        return frames[0][1], {key: result for _, key, result in frames[1:]}

    @classmethod
    def _parse(cls, path) -> tuple[list, int]:
        """The whole frames of the journal at ``path`` and the byte offset where they end."""
        data = Path(path).read_bytes()
        if not data.startswith(cls._MAGIC):
            raise ValueError(f"{path} is not an evaluation journal")
        frames, pos = [], len(cls._MAGIC)
        while pos + 16 <= len(data):
            n = int.from_bytes(data[pos:pos + 8], "little")
            digest, payload = data[pos + 8:pos + 16], data[pos + 16:pos + 16 + n]
            if len(payload) < n or hashlib.sha256(payload).digest()[:8] != digest:
                break
            frames.append(pickle.loads(payload))
            pos += 16 + n
        return frames, pos

    def _write(self, entry) -> None:
        payload = pickle.dumps(entry, protocol=pickle.HIGHEST_PROTOCOL)
        self._file.write(len(payload).to_bytes(8, "little") + hashlib.sha256(payload).digest()[:8] + payload)
        self._file.flush()
        os.fsync(self._file.fileno())

    def add(self, key: tuple, result: EpisodeResult) -> None:
        """Record a finished episode (on disk before this returns)."""
        self._write(("episode", key, result))
        self.entries[key] = result

    def close(self) -> None:
        """Close the file (every entry is already on disk)."""
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _job_key(job) -> tuple:
    policy_name, task, seed, trace = job
    return policy_name, task.name, seed, trace


def evaluate(policies: dict, tasks, seeds, *, n_workers: int = 1, n_threads: int = 1, trace_seeds=(),
             progress=None, journal: EpisodeJournal | None = None) -> list:
    """Run every policy on every task from every seed; a list of :class:`EpisodeResult`, ordered by policy,
    task and seed as given, whatever the number of workers.

    Args:
        policies: name -> a policy with ``predict`` (and optionally ``env_kwargs``), or a factory
            ``task_id -> policy``; each must pickle when ``n_workers > 1`` (a factory can load a saved model
            inside the worker).
        tasks: :class:`Task` entries, or registered ids (their defaults).
        seeds: reset seeds (use :func:`evaluation_seeds`).
        n_workers: processes (1: in this process).  Each builds an environment per cell it meets.
        n_threads: with ``n_workers=1``, threads of this process that run the episodes (each with its own
            copy of the policies and environments, as a worker process has); the results are the same.
        trace_seeds: seeds whose episodes also record a trace (``EpisodeRecord.trace``).
        progress: called with the number of episodes finished after each one (for a progress bar; the
            episodes a journal already had count as finished at the start).
        journal: an :class:`EpisodeJournal`: episodes it has are taken from it, not run again, and every
            episode run is added to it as it finishes, so that an interrupted call resumes.

    Raises:
        ValueError: no policies, tasks or seeds, repeated seeds, fewer than one worker or thread, or both
            several workers and several threads.
    """
    tasks = [t if isinstance(t, Task) else Task(t.split("/")[-1], t) for t in tasks]
    seeds = [int(s) for s in seeds]
    if not policies or not tasks or not seeds:
        raise ValueError("evaluate needs at least one policy, one task and one seed")
    if len(set(seeds)) != len(seeds) or len({t.name for t in tasks}) != len(tasks):
        raise ValueError("seeds and task names must not repeat")
    if n_workers < 1 or n_threads < 1:
        raise ValueError(f"n_workers and n_threads must be >= 1, got {n_workers!r} and {n_threads!r}")
    if n_workers > 1 and n_threads > 1:
        raise ValueError("give several workers (processes) or several threads, not both")
    trace_seeds = set(trace_seeds)
    jobs = [(p, t, s, s in trace_seeds) for p in policies for t in tasks for s in seeds]
    results = [None] * len(jobs)
    todo = list(range(len(jobs)))
    if journal is not None:
        for i, job in enumerate(jobs):
            results[i] = journal.entries.get(_job_key(job))
        todo = [i for i in todo if results[i] is None]
    finished = len(jobs) - len(todo)
    if progress is not None and finished:
        progress(finished)

    def record(i: int, result: EpisodeResult) -> None:
        nonlocal finished
        results[i] = result
        if journal is not None:
            journal.add(_job_key(jobs[i]), result)
        finished += 1
        if progress is not None:
            progress(finished)

    if not todo:
        return results
    if n_workers == 1 and n_threads == 1:
        _init_worker(policies)
        _one_torch_thread()  # one observation a step: one thread is faster, and far faster beside other work
        try:
            try:
                for i in todo:
                    record(i, _run_job(jobs[i]))
            finally:
                _restore_torch_threads()
        finally:
            _close_worker_envs()
        return results
    # Longest tasks first, so that no worker is left with one long episode at the end.
    cost = {t.name: _episode_cost(t) for t in tasks}
    order = sorted(todo, key=lambda i: -cost[jobs[i][1].name])
    if n_threads > 1:
        _run_on_threads(policies, jobs, order, n_threads, record)
        return results
    context = multiprocessing.get_context("forkserver")
    pool = ProcessPoolExecutor(max_workers=n_workers, mp_context=context, initializer=_init_worker,
                               initargs=(policies, True))
    try:
        futures = {pool.submit(_run_job, jobs[i]): i for i in order}
        for future in as_completed(futures):
            record(futures[future], future.result())  # a worker's error is raised here
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)  # drop what has not started
        raise
    pool.shutdown(wait=True)
    return results


def _episode_cost(task: Task) -> float:
    """A task's time limit (s), the rough cost of an episode, for ordering the jobs: the environment's own
    ``episode_duration``, asked of it (a task's arguments may change it)."""
    import gymnasium as gym

    env = gym.make(task.env_id, **task.kwargs)
    try:
        return float(env.unwrapped.episode_duration)
    finally:
        env.close()


def _close_worker_envs() -> None:
    for _, env in _WORKER.get("envs", {}).values():
        env.close()
    _WORKER.clear()


# ---------------------------------------------------------------------------------------------- summaries
#: The metrics a cell is summarised by: (name, EpisodeRecord field or function of one, unit).
METRICS = (
    ("success", "success", "fraction"),  # the objective first, then the return
    ("return", "episode_return", "-"),
    ("fell", "fell", "fraction"),
    ("climbed", "climbed_m", "m"),
    ("climb speed", "climb_speed_m_s", "m/s"),
    ("time to success", "time_to_success_s", "s"),
    ("energy per metre", "motor_energy_per_metre", "N^2 m s"),
    ("peak motor torque", "peak_motor_torque_nm", "N m"),
    ("saturated", "saturated_s", "s"),
    ("peak hold force", "peak_hold_force_n", "N"),
    ("peak hold torque", "peak_hold_torque_nm", "N m"),
    ("peak grip slip", "peak_grip_slip_m", "m"),
    ("climb after release", "climbed_after_release_m", "m"),
)


def iqm(values, axis=-1):
    """Interquartile mean: the mean of the middle 50 % (:func:`scipy.stats.trim_mean` with 25 % cut each side)."""
    from scipy.stats import trim_mean

    return trim_mean(values, 0.25, axis=axis)


def confidence_interval(values, statistic=np.mean, confidence: float = 0.95, n_resamples: int = 2000,
                        seed: int = 0) -> tuple[float, float, float]:
    """``(statistic, low, high)`` of ``values`` with a percentile bootstrap interval
    (:func:`scipy.stats.bootstrap`, seeded).  NaN values are dropped first; none left gives NaNs, one value or
    identical values give the value as both ends (there is no spread to resample)."""
    from scipy.stats import bootstrap

    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    point = float(statistic(x))
    if x.size == 1 or np.all(x == x[0]):
        return point, point, point
    res = bootstrap((x,), lambda v, axis=-1: statistic(v, axis=axis), confidence_level=confidence,
                    n_resamples=n_resamples, method="percentile", rng=np.random.default_rng(seed), vectorized=True)
    return point, float(res.confidence_interval.low), float(res.confidence_interval.high)


def summarize(records, confidence: float = 0.95, n_resamples: int = 2000) -> dict:
    """Per metric of :data:`METRICS`: ``{"mean", "low", "high", "n"}`` over ``records`` (``n`` counts the
    finite values: time to success and energy per metre exist only for episodes that succeeded or climbed),
    and for the return also ``"iqm", "iqm_low", "iqm_high"``, for the success rate also its Wilson score interval
    ``"wilson_low", "wilson_high"`` (:func:`snake_gym.stats.success_interval`: a bootstrap over 5 of 5 gives
    [1, 1], Wilson [0.57, 1]); ``"episodes"`` is the number of records."""
    from snake_gym.stats import success_interval

    out = {"episodes": len(records)}
    for name, attr, _unit in METRICS:
        values = np.array([float(getattr(r, attr)) for r in records])
        mean, low, high = confidence_interval(values, np.mean, confidence, n_resamples)
        out[name] = {"mean": mean, "low": low, "high": high, "n": int(np.count_nonzero(~np.isnan(values)))}
        if name == "return":
            q, q_low, q_high = confidence_interval(values, iqm, confidence, n_resamples)
            out[name].update(iqm=q, iqm_low=q_low, iqm_high=q_high)
        if name == "success" and records:
            _, w_low, w_high = success_interval(values.astype(bool), confidence)
            out[name].update(wilson_low=w_low, wilson_high=w_high)
    return out
