"""Score matrices over runs: a row's ``runs x columns`` means of a metric, the normalised return, the median
run."""

from __future__ import annotations

import numpy as np

from snake_gym import stats


def success(record) -> float:
    """An episode's success as a score (1 or 0)."""
    return float(record.success)


def episode_return(record) -> float:
    """An episode's return."""
    return record.episode_return


def score_matrices(cols, episodes: dict, rows: dict, metric=success) -> dict[str, np.ndarray]:
    """``{row: runs x columns}`` of ``metric``'s mean over each run's episodes (NaN: no entry there), from
    ``episodes[(policy, column name)]`` (lists of records) and ``rows`` (:mod:`snake_gym.comparison.runs`)."""
    out = {}
    for row, run_policies in rows.items():
        m = np.full((len(run_policies), len(cols)), np.nan)
        for i, policy_for in enumerate(run_policies):
            for j, c in enumerate(cols):
                policy = policy_for(c.name, c.context)
                if policy is not None and (policy, c.name) in episodes:
                    m[i, j] = float(np.mean([metric(r) for r in episodes[(policy, c.name)]]))
        out[row] = m
    return out


def run_episodes(cols, episodes: dict, rows: dict, row: str, j: int, metric=success) -> list[np.ndarray] | None:
    """Each run of ``row``'s per-episode scores on column ``j`` (None if a run has no entry there)."""
    c = cols[j]
    out = []
    for policy_for in rows[row]:
        policy = policy_for(c.name, c.context)
        if policy is None or (policy, c.name) not in episodes:
            return None
        out.append(np.array([metric(r) for r in episodes[(policy, c.name)]], dtype=float))
    return out


def run_outcomes(cols, episodes: dict, rows: dict, metric=success) -> dict[str, dict[str, dict]]:
    """``{row: {column name: {"seeds": [...], "runs": runs x seeds}}}``: each run's per-episode ``metric`` on
    each column, in the order of the seeds it played there (sorted), so that two rows are compared seed by
    seed on the seeds they share (:func:`snake_gym.comparison.paired.paired_over_runs`).  A column where a
    run of the row has no entry is left out of the row.

    Raises:
        ValueError: a seed twice in a run's episodes on a column, or two runs of a row on other seeds there.
    """
    out = {}
    for row, run_policies in rows.items():
        mine = {}
        for c in cols:
            runs, seeds = [], None
            for policy_for in run_policies:
                policy = policy_for(c.name, c.context)
                if policy is None or (policy, c.name) not in episodes:
                    break
                records = sorted(episodes[(policy, c.name)], key=lambda r: r.seed)
                played = [r.seed for r in records]
                if len(set(played)) != len(played) or (seeds is not None and played != seeds):
                    raise ValueError(f"{row!r} on {c.name!r}: a run's seeds {played} (each once, and the same "
                                     "in every run of a row)")
                seeds = played
                runs.append([metric(r) for r in records])
            else:
                mine[c.name] = {"seeds": seeds, "runs": runs}
        out[row] = mine
    return out


def worst_grid_returns(env_ids, tuned: dict) -> np.ndarray:
    """Per task, the fixed-offset grid's worst mean return (``tuned``: ``baselines/fixed_offsets.json``)."""
    return np.array([min(r["mean_return"] for r in tuned["tasks"][env_id]["grid"]) for env_id in env_ids])


def normalised_returns(returns: dict, named: list[int], worst, best) -> dict[str, np.ndarray]:
    """``{row: runs x named contexts}`` of the return normalised per context (0: ``worst``, 1: ``best``) on the
    columns ``named``, for each row with an entry on every one of them."""
    return {row: stats.normalised(m[:, named], worst, best) for row, m in returns.items()
            if not np.isnan(np.asarray(m, dtype=float)[:, named]).any()}


def grid_worst(record: dict, tuned: dict, col_groups=None) -> dict[str, float]:
    """``{named context: the grid's worst mean return}`` a table's ``record`` is normalised by: the record's
    own ``normalisation_worst`` where it has one (the grid search it was made with), else read from ``tuned``
    (``baselines/fixed_offsets.json``) and kept in the record, so that a later tuning does not change the
    figures of a record made before it.  ``col_groups``: each column's group (default the record's
    ``groups``)."""
    import snake_gym

    if "normalisation_worst" not in record:
        groups = col_groups if col_groups is not None else [record["groups"][n] for n in record["columns"]]
        named = [n for n, g in zip(record["columns"], groups) if g == "named"]
        worst = worst_grid_returns([snake_gym.task_id(n) for n in named], tuned)
        record["normalisation_worst"] = {n: float(w) for n, w in zip(named, worst)}
    return record["normalisation_worst"]


def normalised_named(mean_return: dict, names, col_groups, tuned: dict, worst: dict | None = None) -> dict[str, np.ndarray]:
    """A record's ``normalised_return_named`` from its ``mean_return`` matrices (``{row: runs x columns}``):
    on each named context (the columns of group ``named``), 0 the fixed-offset grid's worst point (``worst``,
    ``{context: return}``, else from ``tuned``: ``baselines/fixed_offsets.json``), 1 the per-task fixed rho's
    first selection on the same seeds.

    The tables take these arrays as they are: their memory layout orders the sums of the aggregates, so an
    aggregate of the same values read back from a list may differ in its last bit."""
    import snake_gym
    from snake_gym.comparison.names import PER_TASK_NAME

    returns = {row: np.asarray(m, dtype=float) for row, m in mean_return.items()}
    named = [j for j, g in enumerate(col_groups) if g == "named"]
    if worst is None:
        worst = worst_grid_returns([snake_gym.task_id(names[j]) for j in named], tuned)
    else:
        worst = np.array([worst[names[j]] for j in named])
    best = returns[PER_TASK_NAME][0, named]
    return normalised_returns(returns, named, worst, best)


def median_run(scores, tie_breaks) -> int:
    """The index of the run of the median score (the lower median for an even count), ``tie_breaks`` (the
    normalised return) ordering equal scores, then the index."""
    order = sorted(range(len(scores)), key=lambda i: (scores[i], tie_breaks[i], i))
    return order[(len(order) - 1) // 2]
