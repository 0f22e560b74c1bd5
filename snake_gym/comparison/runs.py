"""The runs of a comparison and their episodes: the generalist's training runs (read through the sweep's
store), the fixed baselines' selection runs, and the journalled evaluations that score them.

A *row* of a table is a policy over runs: ``{row: [one function per run, (column name, named context or
None) -> the name of the policy evaluated there, or None where the run has no entry]}``.  The per-task fixed
rho is told its task, so its run ``k`` is the ``k``-th selection run's winner of each named context, and has
no entry on a family split; a policy of one run (the paper's controllers, a specialist) is its own run.
"""

from __future__ import annotations

import functools
import json
import os
import time
from pathlib import Path

import snake_gym
from baselines.selection import point_key, point_name, policy_of
from snake_gym.evaluation import EpisodeJournal, code_digest, evaluate
from snake_gym.learned import find_learned_policies
from snake_gym.provenance import files_digest
from snake_gym.sweep.store import TrialStore


def training_runs(folders, variant: str | None = None, exclude=()) -> list[dict]:
    """The finished training trials of the family in one or more sweep folders (:class:`TrialStore`), by
    training seed: ``{"seed", "trial", "model", "env_id", "training"}`` (the trial's model folder under ``models/``, the
    training's metadata).  Several folders let runs added later (another sitting, other code) join the first.
    ``variant``: only the trials of this campaign variant (their configuration's ``variant``, e.g. the learners'
    final runs in ``sweeps/learners``); ``exclude``: trial ids left out (a campaign's trials that its files no
    longer make: :func:`snake_gym.sweep.campaign.stale_trials`).

    Raises:
        SystemExit: no finished training trial of the family (of ``variant``) there, or one training seed twice.
    """
    folders = [Path(folders)] if isinstance(folders, (str, Path)) else [Path(f) for f in folders]
    runs = []
    for store in map(TrialStore, folders):
        for tid, entry in store.entries().items():
            config = entry.get("config", {})
            if (config.get("kind") != "train" or config.get("env_id") != snake_gym.FAMILY_ID
                    or entry.get("status") != "done" or (variant is not None and config.get("variant") != variant)
                    or tid in exclude):
                continue
            model = store.models_dir / tid
            if not (model / "model.zip").is_file():
                continue
            runs.append({"seed": config["seed"], "trial": tid, "model": model, "env_id": config["env_id"],
                         "training": entry.get("training") or json.loads((model / "metadata.json").read_text())})
    if not runs:
        of = f" of variant {variant!r}" if variant is not None else ""
        raise SystemExit(f"{', '.join(map(str, folders))}: no finished training trial of {snake_gym.FAMILY_ID}{of} "
                         "(run the sweep first: scripts/generalist.py's docstring)")
    seeds = [r["seed"] for r in runs]
    if len(set(seeds)) != len(seeds):
        raise SystemExit(f"training seeds {sorted(seeds)}: a seed twice among the folders' runs (a campaign's store "
                         "holds several variants' runs: pass --variant)")
    return sorted(runs, key=lambda r: r["seed"])


def learned_run(run: dict):
    """The policy factory of a training run (:func:`training_runs`), as :func:`evaluate` takes it."""
    return find_learned_policies(run["model"].parent)[run["model"].name]


# ------------------------------------------------------------------------------------ the fixed baselines
def family_points(selection: dict) -> list[tuple[str, float, float]]:
    """The best single fixed rho's runs: each family selection run's winner (``baselines/fixed_selection.json``)."""
    return [point_key(run["winner"]) for run in selection["family"]["runs"]]


def per_task_points(selection: dict) -> dict[str, list[tuple[str, float, float]]]:
    """The per-task fixed rho's runs: ``{named context: each of its selection runs' winners}``."""
    return {snake_gym.task_name(env_id): [point_key(run["winner"]) for run in entry["runs"]]
            for env_id, entry in selection["per_task"].items()}


def point_policies(points, context: str | None = None) -> dict:
    """``{name: policy}`` for each distinct point of ``points``, in their order: named by the point, or with
    ``context`` as the per-task rho's winner there (:func:`per_task_policy`)."""
    return {point_name(p) if context is None else per_task_policy(context, p): policy_of(p)
            for p in dict.fromkeys(points)}


def per_task_policy(context: str, point) -> str:
    """The name under which the per-task rho's winner ``point`` is evaluated on ``context``."""
    return f"{context}|{point_name(point)}"


def fixed_rows(selection: dict, source="the selection") -> dict[str, list]:
    """The two fixed baselines' rows (module docstring): the family's and the per-task rho's.

    Raises:
        SystemExit: the per-task selections (of ``source``, a file) do not all have the same number of runs.
    """
    from snake_gym.comparison.names import FAMILY_NAME, PER_TASK_NAME

    per_task = per_task_points(selection)
    n_runs = {len(points) for points in per_task.values()}
    if len(n_runs) != 1:
        raise SystemExit(f"{source}: the per-task selections do not all have the same number of runs; finish "
                         "`scripts/fixed_baselines.py select` first")
    return {FAMILY_NAME: runs_row([point_name(p) for p in family_points(selection)]),
            PER_TASK_NAME: [functools.partial(_per_task, per_task, k) for k in range(n_runs.pop())]}


def runs_row(policies) -> list:
    """A row whose run ``i`` is the policy named ``policies[i]`` on every column."""
    return [functools.partial(_always, name) for name in policies]


def own_rows(names) -> dict[str, list]:
    """Rows of one run each, the policy itself (the paper's controllers, a specialist)."""
    return {name: runs_row([name]) for name in names}


def _always(policy, column, context):
    return policy


def _per_task(per_task, k, column, context):
    return None if context is None else per_task_policy(context, per_task[context][k])


# ------------------------------------------------------------------------------------------- the journals
def journalled(label: str, policies: dict, tasks: list, seeds: list, *, folder, workers: int, extra=None) -> list:
    """:func:`evaluate` through an :class:`EpisodeJournal` ``folder/generalist-<label>-<code digest>.journal``,
    so that an interrupted evaluation resumes; ``extra`` joins its fingerprint (the learned models' digests).
    One journal per code version: changed code runs the episodes again in a journal of its own rather than
    meeting the old one's fingerprint."""
    code = code_digest()
    fingerprint = {"policies": sorted(policies), "extra": extra,
                   "tasks": [(t.name, t.env_id, sorted(t.kwargs.items())) for t in tasks], "seeds": list(seeds),
                   "code": code}
    started = time.perf_counter()
    with EpisodeJournal(Path(folder) / f"generalist-{label}-{code}.journal", fingerprint) as journal:
        done = len(journal.entries)
        results = evaluate(policies, tasks, list(seeds), n_workers=workers, journal=journal)
    print(f"  {label}: {len(policies)} policies x {len(tasks)} columns x {len(seeds)} seeds "
          f"({done} from the journal, {time.perf_counter() - started:.0f} s)", flush=True)
    return results


def add_episodes(episodes: dict, results) -> dict:
    """``episodes[(policy, task)]`` extended with the records of ``results``, in their order."""
    for r in results:
        episodes.setdefault((r.policy, r.task), []).append(r.record)
    return episodes


def describe_entry(entry, root=None):
    """A policy entry in words that name what it computes (no memory addresses): a journal's fingerprint, and
    the main job's record of its policies.  ``root``: a folder whose paths among a factory's arguments are
    written relative to it (a record read on another machine), or None to keep them as given."""
    if isinstance(entry, functools.partial):
        keywords = sorted(entry.keywords.items())
        if root is not None:  # (without a root, the fingerprint's form, as journals were written)
            keywords = [(k, _relative(v, root)) for k, v in keywords]
        return [describe_entry(entry.func, root), [_relative(a, root) for a in entry.args], keywords]
    if hasattr(entry, "predict"):
        return repr(entry)
    return f"{getattr(entry, '__module__', '?')}.{getattr(entry, '__qualname__', repr(entry))}"


def _relative(argument, root) -> str:
    """``argument`` as text, relative to ``root`` where it is a path inside it (a ``Path``, or an absolute path
    as a string: other text is kept as it is, wherever the job runs)."""
    is_path = isinstance(argument, Path) or (isinstance(argument, str) and os.path.isabs(argument))
    if root is not None and is_path:
        try:
            return Path(argument).absolute().relative_to(Path(root).absolute()).as_posix()
        except ValueError:
            pass
    return str(argument)


def evaluation_fingerprint(entries: dict, tasks, seeds, grid_seeds: int, root) -> dict:
    """What the main job's results depend on, for its resume journals: the policies (the learned ones by the
    bytes of their files, :func:`files_digest` from ``root``), the tasks and seeds, the fronts' seeds and the
    package's source.  A journal written under another fingerprint is not resumed from."""
    learned = [Path(e.args[0]) for e in entries.values() if isinstance(e, functools.partial) and e.args]
    return {
        "policies": {name: describe_entry(e) for name, e in entries.items()},
        "tasks": [(t.name, t.env_id, sorted(t.kwargs.items())) for t in tasks], "seeds": list(seeds),
        "grid_seeds": grid_seeds,
        "models": files_digest([f for folder in learned for f in folder.rglob("*") if f.is_file()], root),
        "code": code_digest(),
    }
