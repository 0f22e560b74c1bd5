"""One evaluation's paired comparisons: a policy against a baseline on each task, over the seeds both played.

Every policy of an evaluation plays the same seeds, so its success on a task is compared with a baseline's seed
by seed: the difference of the two success rates with Newcombe's paired score interval
(:func:`snake_gym.stats.paired_difference_interval`), McNemar's exact test of the discordant seeds
(:func:`snake_gym.stats.mcnemar_exact`), and the verdict of :mod:`snake_gym.comparison.verdicts` (non-inferiority
where the baseline succeeds >= 90 %, superiority below).  These are the intervals of one run of each policy over
its episodes.  Over runs (:func:`paired_over_runs`: the tables over runs, :mod:`snake_gym.comparison.fixed`),
the interval is the stratified bootstrap of :func:`snake_gym.stats.stratified_paired_interval`, which adds the
variance of the runs (independent selection or training runs) to that of the seeds.
"""

from __future__ import annotations

import numpy as np

from baselines import SCHEDULED_NAME
from snake_gym.comparison.names import FAMILY_NAME, headline_generalist
from snake_gym.comparison.verdicts import verdict
from snake_gym.stats import (
    mcnemar_exact,
    paired_difference_interval,
    rate_difference_interval,
    stratified_paired_interval,
)


def headline_pairs(generalist: str | None = None) -> tuple[tuple[str, str], ...]:
    """The headline's pairs, ``(policy, baseline)``: the generalist (``generalist``, by default the headline's:
    :func:`~snake_gym.comparison.names.headline_generalist`) against the best single fixed rho (the fair
    baseline: one setting, selected on the family's training split) and against the paper's IV-A; once the
    scheduled rho is shipped, the generalist against it (a learner that cannot beat a law of 12 numbers has
    learned nothing worth shipping) and it against the best single fixed rho (issue 36's targets).  A pair
    with a policy missing from a table is left out."""
    g = headline_generalist() if generalist is None else generalist
    return ((g, FAMILY_NAME), (g, "IV-A curvature compliance"), (g, SCHEDULED_NAME), (SCHEDULED_NAME, FAMILY_NAME))


def _successes(results, policy: str, task: str) -> dict[int, bool]:
    return {r.record.seed: bool(r.record.success) for r in results if r.policy == policy and r.task == task}


def paired_row(results, policy: str, baseline: str, task: str) -> dict:
    """The comparison of ``policy`` with ``baseline`` on ``task`` over their common seeds, from an evaluation's
    :class:`~snake_gym.evaluation.EpisodeResult` list: ``{"seeds", "policy_success", "baseline_success",
    "difference", "low", "high", "mcnemar_b", "mcnemar_c", "mcnemar_p", "test", "met", "verdict"}``.

    Raises:
        ValueError: the two have no seed in common on ``task``.
    """
    x, y = _successes(results, policy, task), _successes(results, baseline, task)
    seeds = sorted(set(x) & set(y))
    if not seeds:
        raise ValueError(f"{policy!r} and {baseline!r} have no seed in common on {task!r}")
    xs, ys = [x[s] for s in seeds], [y[s] for s in seeds]
    difference, low, high = paired_difference_interval(xs, ys)
    test = mcnemar_exact(xs, ys)
    baseline_success = sum(ys) / len(ys)
    v = verdict(baseline_success, max(-1.0, min(1.0, low)))
    return {"seeds": len(seeds), "policy_success": sum(xs) / len(xs), "baseline_success": baseline_success,
            "difference": difference, "low": low, "high": high, "mcnemar_b": test.b, "mcnemar_c": test.c,
            "mcnemar_p": test.pvalue, "test": v.test, "met": v.met, "verdict": v.text}


def paired_comparisons(results, names, tasks, pairs=None) -> dict:
    """``{"<policy> vs <baseline>": {task: paired_row}}`` for each pair of ``pairs`` (default
    :func:`headline_pairs`) whose two policies are among ``names`` (a pair with a missing policy is left out),
    on every task of ``tasks`` (names)."""
    pairs = headline_pairs() if pairs is None else pairs
    return {f"{a} vs {b}": {t: paired_row(results, a, b, t) for t in tasks}
            for a, b in pairs if a in names and b in names}


def paired_table(rows: dict) -> str:
    """One Markdown table of a pair's :func:`paired_row` rows by task."""
    lines = ["| task | policy % | baseline % | difference, points [95 % paired interval] | McNemar p "
             "(discordant seeds) | test | verdict |", "|---|---|---|---|---|---|---|"]
    for task, r in rows.items():
        lines.append(f"| {task} | {100 * r['policy_success']:.0f} | {100 * r['baseline_success']:.0f} | "
                     f"{100 * r['difference']:+.0f} [{100 * r['low']:+.0f}, {100 * r['high']:+.0f}] | "
                     f"{r['mcnemar_p']:.3g} ({r['mcnemar_b']} vs {r['mcnemar_c']}) | {r['test']} | "
                     f"{'**met**' if r['met'] else 'not met'} |")
    return "\n".join(lines) + "\n"


def paired_section(comparisons: dict) -> str:
    """Every pair's table under a heading of its own, for a summary page; empty without pairs."""
    parts = []
    for pair, rows in comparisons.items():
        n = sorted({r["seeds"] for r in rows.values()})
        parts.append(f"### {pair}\n\nOver the {'/'.join(map(str, n))} seeds both played on each task; the "
                     "verdict asks non-inferiority (lower bound above -5 points) where the baseline succeeds "
                     f">= 90 %, superiority (above 0) below:\n\n{paired_table(rows)}")
    return "\n".join(parts)


# ------------------------------------------------------------------------------------------------ over runs
def paired_over_runs(outcomes: dict, policy: str, baseline: str, columns, *, rng: np.random.Generator) -> dict:
    """``{column: row}``: ``policy`` against ``baseline`` on each of ``columns`` over their runs and the seeds
    both played there, from ``outcomes`` (``{row: {column: {"seeds", "runs"}}}`` of successes:
    :func:`snake_gym.comparison.scores.run_outcomes`).  A row is ``{"runs": [policy's, baseline's], "seeds",
    "policy_success", "baseline_success", "difference", "low", "high", "bootstrap", "seeds_interval",
    "interval", "test", "met", "verdict"}``; the success rates are the means over runs and common seeds.

    Two intervals of the difference, and the verdict (:mod:`snake_gym.comparison.verdicts`, on the baseline's
    mean success) reads the lower of their lower bounds (``low``; ``high`` the higher upper bound;
    ``"interval"`` names the one whose lower bound it is):

    * ``"bootstrap"``: the 95 % stratified bootstrap of :func:`~snake_gym.stats.stratified_paired_interval`
      (the runs of each resampled apart, one draw of seeds for both), which carries the runs' variance;
    * ``"seeds_interval"``: Newcombe's interval of the two rates (:func:`~snake_gym.stats.rate_difference_interval`)
      over the number of common seeds: every run of both plays the same seeds, so the seeds are the
      independent draws, however many runs there are (five identical runs are one run's evidence).

    The bootstrap alone is not enough at the boundary: where the policy loses no seed to the baseline every
    resample is >= 0 and its lower bound is 0 (10 of 10 against 9 of 10 would be "non-inferior"), and where
    every episode of both is alike it is a point.  Newcombe's bound stays below: 10 of 10 against 9 of 10 gives
    -0.19, 50 tied seeds -0.071, both not met; so with 50 seeds ties cannot show non-inferiority, and a
    difference the seeds show clearly (100 % against 0 % on 10 seeds: +0.61) still shows superiority.

    Raises:
        KeyError: ``policy`` or ``baseline`` has no outcomes on a column.
        ValueError: the two share no seed on a column.
    """
    out = {}
    for column in columns:
        for name in (policy, baseline):
            if column not in outcomes.get(name, {}):
                raise KeyError(f"{name!r} has no outcomes on {column!r}")
        a, b = outcomes[policy][column], outcomes[baseline][column]
        common = sorted(set(a["seeds"]) & set(b["seeds"]))
        if not common:
            raise ValueError(f"{column!r}: {policy!r} and {baseline!r} share no seed")
        x = np.asarray(a["runs"], dtype=float)[:, [a["seeds"].index(s) for s in common]]
        y = np.asarray(b["runs"], dtype=float)[:, [b["seeds"].index(s) for s in common]]
        difference, boot_low, boot_high = stratified_paired_interval(x[:, None, :], y[:, None, :], rng=rng)
        _, seeds_low, seeds_high = rate_difference_interval(float(x.mean()), len(common), float(y.mean()), len(common))
        low, high = min(boot_low, seeds_low), max(boot_high, seeds_high)
        v = verdict(float(y.mean()), max(-1.0, min(1.0, low)))
        out[column] = {"runs": [x.shape[0], y.shape[0]], "seeds": len(common), "policy_success": float(x.mean()),
                       "baseline_success": float(y.mean()), "difference": difference, "low": low, "high": high,
                       "bootstrap": [boot_low, boot_high], "seeds_interval": [seeds_low, seeds_high],
                       "interval": "stratified bootstrap" if boot_low <= seeds_low else "Newcombe over the seeds",
                       "test": v.test, "met": v.met, "verdict": v.text}
    return out


def paired_runs_table(rows: dict) -> list[str]:
    """A pair's :func:`paired_over_runs` rows as Markdown lines, one per column."""
    lines = ["| context | runs (policy, baseline) x seeds | policy % | baseline % | difference, points [95 %: "
             "the wider of the stratified paired bootstrap and Newcombe's over the seeds] | test | verdict |",
             "|---|---|---|---|---|---|---|"]
    for column, r in rows.items():
        lines.append(f"| {column} | {r['runs'][0]}, {r['runs'][1]} x {r['seeds']} | {100 * r['policy_success']:.0f} | "
                     f"{100 * r['baseline_success']:.0f} | {100 * r['difference']:+.0f} [{100 * r['low']:+.0f}, "
                     f"{100 * r['high']:+.0f}]{'' if r['interval'] == 'stratified bootstrap' else ' (Newcombe over the seeds)'}"
                     f" | {r['test']} | {'**met**' if r['met'] else 'not met'} |")
    return lines


def paired_runs_lines(record: dict, pairs, columns) -> list[str]:
    """The paired verdicts over runs of ``pairs`` (``(policy, baseline)``; a pair with a row missing from the
    record is left out) on ``columns``, as Markdown lines under a heading; sets ``record["paired"]``
    (``{"<policy> vs <baseline>": {column: row}}``, :func:`paired_over_runs`) from ``record["outcomes"]``
    (:func:`snake_gym.comparison.scores.run_outcomes`).  The bootstrap draws from a generator of its own,
    ``[record["bootstrap_seed"], 2]``, so that it moves no table drawn before it."""
    lines = ["## Paired verdicts over runs", ""]
    outcomes = record.get("outcomes")
    record["paired"] = {}
    if not outcomes:
        return lines + ["This record keeps no per-seed successes (made before issue 35): no paired verdict."]
    rng = np.random.default_rng([record["bootstrap_seed"], 2])
    lines += ["Per context, the policy's success less the baseline's over both rows' runs and the seeds they "
              "share. The interval is the wider of a 95 % stratified paired bootstrap (`snake_gym.stats."
              "stratified_paired_interval`: the runs of each resampled apart, one draw of seeds for both) and "
              "Newcombe's interval of the two rates over the common seeds (`rate_difference_interval`: the runs "
              "share their seeds, so the seeds are the independent draws), marked where it is the second. The "
              "verdict (`snake_gym.comparison.verdicts`) asks non-inferiority (lower bound above -5 points) where "
              "the baseline succeeds >= 90 %, superiority (above 0) below."]
    for policy, baseline in pairs:
        if policy not in outcomes or baseline not in outcomes:
            continue
        rows = paired_over_runs(outcomes, policy, baseline, columns, rng=rng)
        record["paired"][f"{policy} vs {baseline}"] = rows
        met = sum(r["met"] for r in rows.values())
        lines += ["", f"### {policy} vs {baseline}", "", *paired_runs_table(rows), "",
                  f"Met on {met} of {len(rows)} contexts."]
    return lines


__all__ = ["headline_pairs", "paired_comparisons", "paired_over_runs", "paired_row", "paired_runs_lines",
           "paired_runs_table", "paired_section", "paired_table"]
