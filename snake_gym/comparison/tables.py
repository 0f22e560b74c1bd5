"""The comparison's interval tables over runs, as Markdown lines, each filling a ``summary`` as it goes.

Every interval is a 95 % stratified bootstrap over runs (:mod:`snake_gym.stats`), drawn from one generator
in the order the tables are made: the numbers of a table depend on the tables made before it from the same
generator, so the order (groups, normalised return, improvement, per context) is part of each table's result.
``col_groups`` is the group of each column (:mod:`snake_gym.comparison.columns`), in the matrices' order.
"""

from __future__ import annotations

import numpy as np

from snake_gym import stats


def fmt(triple, digits: int = 2) -> str:
    """``(estimate, low, high)`` as ``"e [low, high]"``."""
    e, lo, hi = triple
    return f"{e:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def _indices(col_groups, group) -> list[int]:
    return [j for j, g in enumerate(col_groups) if g == group]


def group_table(success: dict, col_groups, groups, n_runs: dict, *, rng, summary: dict, first: str = "policy",
                labels=None, missing: str = "") -> list[str]:
    """Per row and group, the IQM and mean of the ``runs x columns`` success matrix with their intervals
    (``summary[row][group] = {"iqm", "mean"}``); ``missing`` where a run has no entry in the group."""
    lines = [f"| {first} | runs | " + " | ".join(labels or groups) + " |", "|---|---|" + "---|" * len(groups)]
    for row, m in success.items():
        cells = []
        for g in groups:
            sub = np.asarray(m, dtype=float)[:, _indices(col_groups, g)]
            if np.isnan(sub).any():
                cells.append(missing)
                continue
            q = stats.interval(sub, stats.iqm, rng=rng)
            mu = stats.interval(sub, stats.mean, rng=rng)
            summary.setdefault(row, {})[g] = {"iqm": q, "mean": mu}
            cells.append(f"{fmt(q)}; {fmt(mu)}")
        lines.append(f"| {row} | {n_runs[row]} | " + " | ".join(cells) + " |")
    return lines


def normalised_table(normalised: dict, *, rng, summary: dict, first: str = "policy") -> list[str]:
    """Per row, the IQM and mean of the normalised return with their intervals
    (``summary[row]["normalised_return_named"]``)."""
    lines = [f"| {first} | IQM | mean |", "|---|---|---|"]
    for row, m in normalised.items():
        q, mu = stats.interval(m, stats.iqm, rng=rng), stats.interval(m, stats.mean, rng=rng)
        summary.setdefault(row, {})["normalised_return_named"] = {"iqm": q, "mean": mu}
        lines.append(f"| {row} | {fmt(q)} | {fmt(mu)} |")
    return lines


def improvement_table(success: dict, reference: str, col_groups, groups, *, rng, summary: dict,
                      labels=None, ceiling: bool = False) -> list[str]:
    """The probability that ``reference`` improves on each other row in success rate, per group, over the
    group's columns both have (``summary[reference]["improvement"]["<row>, <group>"]``).

    With ``ceiling``, each cell adds the most any policy could score there against that row
    (:func:`snake_gym.stats.improvement_ceiling`: a policy at 100 % on every run and column; below 1 where the
    row ties at 100 %), kept in ``summary[reference]["improvement_ceiling"]``; it draws nothing from ``rng``."""
    lines = ["| against | " + " | ".join(labels or groups) + " |", "|---|" + "---|" * len(groups)]
    ours = np.asarray(success[reference], dtype=float)
    for row, m in success.items():
        if row == reference:
            continue
        m = np.asarray(m, dtype=float)
        cells = []
        for g in groups:
            js = [j for j in _indices(col_groups, g) if not np.isnan(m[:, j]).any()]
            if not js:
                cells.append("")
                continue
            p = stats.improvement_interval(ours[:, js], m[:, js], rng=rng)
            summary.setdefault(reference, {}).setdefault("improvement", {})[f"{row}, {g}"] = p
            cells.append(fmt(p))
            if ceiling:
                c = stats.improvement_ceiling(m[:, js])
                summary[reference].setdefault("improvement_ceiling", {})[f"{row}, {g}"] = c
                cells[-1] += f" (ceiling {c:.2f})"
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return lines


def per_context_table(success: dict, names, by_run, *, rng, per_context: dict) -> list[str]:
    """Per column and row, the mean over runs of each run's success rate with a two-level bootstrap interval
    (runs, then each run's episodes: :func:`snake_gym.stats.nested_interval`), and in parentheses the lowest
    and highest run; ``by_run(row, j)`` gives each run's per-episode scores on column ``j`` (None: no entry).
    Fills ``per_context[row][column name]``."""
    lines = ["| context | " + " | ".join(success) + " |", "|---|" + "---|" * len(success)]
    for j, name in enumerate(names):
        cells = []
        for row in success:
            runs = by_run(row, j)
            if runs is None:
                cells.append("")
                continue
            t = stats.nested_interval(runs, rng=rng)
            per_context.setdefault(row, {})[name] = t
            spread = f" ({min(g.mean() for g in runs):.2f}-{max(g.mean() for g in runs):.2f})" if len(runs) > 1 else ""
            cells.append(fmt(t) + spread)
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def spread_table(success: dict, names, first: str = "baseline") -> list[str]:
    """Per row and column, the mean success over runs, and in brackets the lowest and highest run."""
    lines = [f"| {first} | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for row, m in success.items():
        m = np.asarray(m, dtype=float)
        cells = ["" if np.isnan(m[:, j]).any() else
                 (f"{m[:, j].mean():.2f}" + (f" [{m[:, j].min():.1f}-{m[:, j].max():.1f}]" if len(m) > 1 else ""))
                 for j in range(len(names))]
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return lines
