"""The sweep itself: the trials a folder has not finished, run on a back end, kept as they come in, reported."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from snake_gym.evaluation import code_digest
from snake_gym.provenance import commit, stack
from snake_gym.sweep.report import write_report
from snake_gym.sweep.runners import RUNNERS
from snake_gym.sweep.store import TrialStore
from snake_gym.sweep.trials import SweepError, trial_id


def run_sweep(trials: list[dict], out, *, backend: str = "ray", address: str | None = None,
              num_cpus: int | None = None, cpus_per_trial: int = 1, gpus_per_trial: float = 0, retries: int = 2,
              ship_code: bool = False, runtime_env: dict | None = None, restart: bool = False,
              keep_other_code: bool = False, progress: bool = True, meta: dict | None = None, log=None,
              resumable: bool = False) -> dict:
    """Run the ``trials`` that ``out`` has not finished, keep each result there as it comes in, then write
    the merged tables and plots (module docstring).  Returns ``{"entries": {id: stored entry}, "ran": [ids],
    "skipped": [ids], "failed": [ids], "wall_s": s}``.

    Args:
        backend: ``"ray"`` or ``"serial"`` (in this process).
        address: the Ray cluster to join (default ``RAY_ADDRESS``, else a local instance started here);
            ignored when Ray is already initialised in this process.
        num_cpus: CPUs of a local instance (default: all).
        cpus_per_trial: the CPUs Ray reserves for each trial.
        gpus_per_trial: the GPUs Ray reserves for each trial.
        retries: submissions after a trial's first failure.
        ship_code: send the driver's ``snake_gym`` and ``baselines`` to the workers (``runtime_env``
            ``py_modules``), for nodes that do not have this version installed.
        runtime_env: more of Ray's ``runtime_env`` (``{"pip": [...]}``, ``{"env_vars": {...}}``).
        restart: discard the trials ``out`` holds first.
        keep_other_code: keep the finished trials that ran other code than this (a campaign over several
            sittings, where the code moves on between them): each keeps its own code digest and commit, which
            ``trials.csv`` shows, and the report counts them; without it such trials are refused.
        meta: what to record of the sweep in ``summary.json`` (the command line).
        log: where the progress lines go (default: stderr, above the progress bar).
        resumable: train each training trial in the store's ``partial/<id>/`` with checkpoints, going on from
            the newest one a trial cut short left there (:func:`~snake_gym.sweep.trials.run_trial`), and remove
            that folder once the trial's entry is saved; ``backend="serial"`` only.  A campaign longer than a
            sitting commits ``partial/`` between sittings (its checkpoints are small, but for an off-policy
            learner's replay buffer, which stays on the machine: without it such a trial starts again).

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
    if backend not in RUNNERS:
        raise SweepError(f"backend must be 'ray' or 'serial', got {backend!r}")
    if retries < 0 or cpus_per_trial < 1 or gpus_per_trial < 0:
        raise SweepError("retries and gpus_per_trial must be >= 0, cpus_per_trial >= 1")
    if resumable and backend != "serial":
        raise SweepError("resumable trials run with backend='serial' only (their work folders are the driver's)")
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
    for tid in entries:  # a work folder left beside a saved entry (killed between the two): the entry holds it
        store.discard_partial(tid)
    if resumable:  # a trial under way from other code goes on only where finished ones of other code may stay
        under_way = store.partial()
        other = [tid for tid, _ in todo if tid in under_way and under_way[tid]["code"] not in (None, code)]
        if other and not keep_other_code:
            raise SweepError(f"{len(other)} trial(s) under way in {store.partial_dir} were trained so far by other "
                             f"code than this (e.g. {other[0]}); pass keep_other_code=True (--keep-other-code) to "
                             "go on with them (each part's code is recorded), or restart=True to discard them")
    if stale and keep_other_code:
        say_later = f"keeping {len(stale)} finished trial(s) that ran other code than this (keep_other_code)"
    elif stale:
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
    if stale:
        say(say_later)
    ran, failed = [], []
    wall = time.perf_counter()
    report_meta = {**(meta or {}), "backend": backend, "cpus_per_trial": cpus_per_trial,
                   "gpus_per_trial": gpus_per_trial, "retries": retries, "code": code, "commit": commit(),
                   "stack": stack(), "trials_of_other_code": len(stale)}
    if todo:
        if backend == "ray":
            env = dict(runtime_env or {})
            if ship_code:
                import baselines
                import snake_gym

                env["py_modules"] = [*env.get("py_modules", []), str(Path(snake_gym.__file__).parent),
                                     str(Path(baselines.__file__).parent)]
            runner = RUNNERS["ray"](cpus_per_trial, gpus_per_trial, address, num_cpus, env or None)
        else:
            runner = RUNNERS["serial"](cpus_per_trial, gpus_per_trial)
        say(f"running {len(todo)} trial(s) {runner.describe()}")
        errors = {tid: [] for tid, _ in todo}
        configs = dict(todo)
        bar = tqdm(total=len(todo), unit="trial", file=sys.stderr, disable=None if progress else True,
                   desc="trials", dynamic_ncols=True)
        try:
            workdir = (lambda tid: store.workdir(tid)) if resumable else (lambda tid: None)
            for tid, config in todo:
                runner.submit((tid, 1), config, 1, workdir(tid))
            while True:
                finished = runner.wait()
                if not finished and not runner.running():
                    break
                for (tid, attempt), result, error in finished:
                    if error is None:
                        entry = store.save(tid, configs[tid], "done", attempt, errors[tid], result)
                        store.discard_partial(tid)  # the entry holds the result now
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
                            runner.submit((tid, attempt + 1), configs[tid], attempt + 1, workdir(tid))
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


