"""The generalist's comparison over training runs (``scripts/generalist.py``): its episodes, its record
(``docs/evaluation/generalist.json``), the report and plots made from that record, the held-out tasks, and
the record of the shipped run.

The record holds every row's ``runs x columns`` matrices (``success``, ``mean_return``, the normalised
return on the named contexts, the peak force felt on PoleHeld) and, since issue 35, each run's successes seed
by seed (``outcomes``); :func:`report` derives the rest from them (the group aggregates, the probabilities of
improvement with their ceilings, the paired verdicts over runs against
:func:`~snake_gym.comparison.paired.headline_pairs`' baselines, the targets), and the per-context intervals
from each run's episodes.  So the derived numbers of a committed record can be made again from its matrices
(:func:`report` without the episodes keeps its per-context intervals).
"""

from __future__ import annotations

import numpy as np

import snake_gym
from baselines import PAPER_BASELINES
from snake_gym.comparison.columns import GROUPS, SPLITS, by_seeds, indices
from snake_gym.comparison.names import FAMILY_NAME, GENERALIST, SCHEDULED_NAME, SPECIALISTS, generalist_of, run_name
from snake_gym.comparison.paired import headline_pairs, paired_runs_lines
from snake_gym.comparison.plots import profile_plot, runs_plot
from snake_gym.comparison.runs import (
    add_episodes,
    family_points,
    fixed_rows,
    journalled,
    learned_run,
    per_task_points,
    point_policies,
    runs_row,
)
from snake_gym.comparison.scores import grid_worst, normalised_named
from snake_gym.comparison.tables import (
    group_table,
    improvement_table,
    normalised_table,
    per_context_table,
)
from snake_gym.comparison.targets import targets
from snake_gym.learned import learned_name, model_digest, named_learned_policies
from snake_gym.provenance import describe


def _label(row: str) -> str:
    """A row's name as a journal label's part: letters, digits and dashes."""
    return "".join(ch if ch.isalnum() else "-" for ch in row).strip("-")


def evaluate_all(cols, runs, selection: dict, *, journals, workers: int, other_seeds: int = 0, models=None,
                 source="the selection", scheduled: dict | None = None, name: str = GENERALIST,
                 everywhere: dict | None = None) -> tuple[dict, dict]:
    """Every policy's episodes, ``{(policy, column): [records]}``, and the rows
    (:mod:`snake_gym.comparison.runs`): the training ``runs`` (the row ``name``), the fixed baselines of
    ``selection``, the scheduled rho's fits (``scheduled``: ``{name: law}``,
    :func:`snake_gym.comparison.fixed.scheduled_runs`, each fit a run of the row ``scheduled rho`` on every
    column), ``everywhere``'s policies (``{row: policy}``, each a row of one run on every column: the paper's
    IV-A where the targets pair against it on the splits, the generalist shipped before), and with
    ``other_seeds`` the paper's three and the specialists under ``models`` on the named columns (those of them
    not in ``everywhere``).  Every evaluation is journalled in ``journals``: a journal per run and per fit, so a
    run added later is evaluated alone."""
    episodes: dict[tuple[str, str], list] = {}
    groups = by_seeds(cols)
    rows: dict[str, list] = {}
    everywhere = dict(everywhere or {})
    head = "learned" if name == GENERALIST else f"learned-{_label(name)}"  # the generalist's journals as they were
    if runs:
        for run in runs:
            for seeds, group_cols in groups.items():
                add_episodes(episodes, journalled(f"{head}-seed{run['seed']}-{len(seeds)}",
                                                  {run_name(run["seed"], name): learned_run(run)},
                                                  [c.task for c in group_cols], seeds, folder=journals,
                                                  workers=workers, extra=model_digest(run["model"])))
        rows[name] = runs_row([run_name(run["seed"], name) for run in runs])
    for row, policy in everywhere.items():
        import functools

        extra = model_digest(policy.args[0]) if isinstance(policy, functools.partial) and policy.args else None
        for seeds, group_cols in groups.items():
            add_episodes(episodes, journalled(f"everywhere-{_label(row)}-{len(seeds)}", {row: policy},
                                              [c.task for c in group_cols], seeds, folder=journals, workers=workers,
                                              extra=extra))
        rows[row] = runs_row([row])
    fixed = point_policies(family_points(selection))
    for seeds, group_cols in groups.items():
        add_episodes(episodes, journalled(f"family-{len(seeds)}", fixed, [c.task for c in group_cols], seeds,
                                          folder=journals, workers=workers))
    for context, points in per_task_points(selection).items():
        policies = point_policies(points, context)
        for seeds, group_cols in groups.items():
            mine = [c.task for c in group_cols if c.context == context]
            if mine:
                add_episodes(episodes, journalled(f"per-task-{context}-{len(seeds)}", policies, mine, seeds,
                                                  folder=journals, workers=workers))
    rows |= fixed_rows(selection, source)
    if scheduled:
        for name, law in scheduled.items():
            for seeds, group_cols in groups.items():
                add_episodes(episodes, journalled(f"scheduled-{name.rsplit(' ', 1)[-1]}-{len(seeds)}", {name: law},
                                                  [c.task for c in group_cols], seeds, folder=journals,
                                                  workers=workers, extra=repr(law)))
        rows[SCHEDULED_NAME] = runs_row(list(scheduled))
    if other_seeds:
        others = {n: make() for n, make in PAPER_BASELINES.items() if n not in everywhere}
        found = named_learned_policies(models)
        learned = {learned_name(n): n for n in SPECIALISTS if learned_name(n) in found}
        others |= {n: found[n] for n in learned}
        named_cols = [c for c in cols if c.group == "named"]
        import hashlib

        label = f"others-{other_seeds}"  # another set of them journals apart (the first set's label as it was)
        if any(n in everywhere for n in PAPER_BASELINES):
            label += "-" + hashlib.sha256(" ".join(sorted(others)).encode()).hexdigest()[:8]
        add_episodes(episodes, journalled(label, others, [c.task for c in named_cols],
                                          named_cols[0].seeds[:other_seeds], folder=journals, workers=workers,
                                          extra={n: model_digest(models / f) for n, f in learned.items()}))
        for other in others:
            rows[other] = [lambda c, named, other=other: other if (other, c) in episodes else None]
    return episodes, rows


def report(record: dict, seeds: tuple[int, int, int], tuned: dict, by_run=None) -> list[str]:
    """The generalist's table as Markdown lines, from its ``record`` (:func:`make_record`: the matrices and the
    provenance); sets its ``normalised_return_named`` (:func:`~snake_gym.comparison.scores.normalised_named`,
    ``tuned``: ``baselines/fixed_offsets.json``) and adds ``summary``, ``per_context`` and ``targets``.
    ``seeds``: the seeds per named
    context, per variant and per split.  ``by_run(row, j)``: each run's per-episode success on column ``j``
    (:func:`snake_gym.comparison.scores.run_episodes`), for the per-context intervals; without it (a record
    read back) the record's own are kept and their table left out."""
    rng = np.random.default_rng(record["bootstrap_seed"])
    success = {row: np.asarray(m, dtype=float) for row, m in record["success"].items()}
    col_groups = [record["groups"][n] for n in record["columns"]]
    normalised = normalised_named(record["mean_return"], record["columns"], col_groups, tuned,
                                  grid_worst(record, tuned, col_groups))
    record["normalised_return_named"] = {row: m.tolist() for row, m in normalised.items()}
    groups = [g for g in GROUPS if g in col_groups]
    runs = record["training_runs"]
    g = generalist_of(record)
    summary = {}
    algorithms = ", ".join(sorted({r.get("algorithm") or "PPO" for r in runs}))
    title = "The generalist over training runs (issue 24)" if g == GENERALIST else f"{g} over training runs"
    lines = [f"# {title}", "",
             (f"Made by `{record['command']}` at {record['commit'][:12]} on {record['date']}, on "
              f"{describe(record['stack'])}."), "",
             (f"{len(runs)} {algorithms} training runs on {trained_on_text(runs)}'s training distribution (seeds "
              f"{', '.join(str(r['seed']) for r in runs)}), each evaluated on evaluation seeds 100000 up: "
              f"{seeds[0]} per named context, {seeds[1]} per named context at twice its duration, "
              f"with a 1.25 ms physics step and under domain randomisation, {seeds[2]} draws of each "
              "family split.  A run of a fixed baseline is one selection run's winner "
              "(`baselines/fixed_selection.json`); "
              + (f"{', '.join(record['everywhere'])}: one run each, on every column; the other paper's "
                 "controllers and the specialists are one run each " if record.get("everywhere")
                 else "the paper's controllers and the specialists are one run each ")
              + f"and were evaluated on the named contexts only ({record['other_seeds']} seeds)."), "",
             "## Success rate by group (IQM; mean), 95 % stratified bootstrap intervals over runs", ""]
    lines += group_table(success, col_groups, groups, record["runs"], rng=rng, summary=summary)
    six = "six " if col_groups.count("named") == 6 else ""
    lines += ["", (f"Normalised return on the {six}named contexts (0: the grid's worst point there, 1: the per-task "
              "fixed rho's first selection on these seeds), IQM and mean:"), ""]
    lines += normalised_table(normalised, rng=rng, summary=summary)
    if g in success:
        lines += ["", (f"Probability that the {g} improves on each baseline in success rate, with its 95 % "
                  "stratified bootstrap interval (over the contexts of the group both have):"), ""]
        lines += improvement_table(success, g, col_groups, groups, rng=rng, summary=summary,
                                   ceiling=True)
        lines += ["", "The ceiling is the most any policy could score against that row (one at 100 % on every "
                  "run and context, `snake_gym.stats.improvement_ceiling`): where the row succeeds always on a "
                  "context, a tie counts one half."]
    if by_run is not None:
        per_context = {}
        lines += ["", "## Success per context", "", ("Mean over runs of each run's success rate, 95 % two-level "
                  "bootstrap interval (runs, then each run's episodes); in parentheses the lowest and highest "
                  "run."), ""]
        lines += per_context_table(success, record["columns"], by_run, rng=rng, per_context=per_context)
        record["per_context"] = per_context
    record["summary"] = summary
    if g in success:
        named = [n for n, group in zip(record["columns"], col_groups) if group == "named"]
        pairs = list(headline_pairs(g))
        if g != GENERALIST and GENERALIST in success:  # the generalist shipped before, as a baseline of its own
            pairs.append((g, GENERALIST))
        paired_columns = named + [n for n, group in zip(record["columns"], col_groups) if group in SPLITS]
        lines += ["", *paired_runs_lines(record, pairs, named if g == GENERALIST else paired_columns)]
        if record.get("targets_of") == "learners":
            from snake_gym.comparison.learner_targets import learner_targets

            lines += ["", *learner_targets(record)]
        else:
            lines += ["", *targets(record)]
    return lines


def trained_on_text(runs: list) -> str:
    """The ids the training ``runs`` of a record (its ``training_runs``) were trained on, for the report's
    first lines: each run's ``env_id``, or the words of a record that does not name it."""
    ids = sorted({r.get("env_id") or "" for r in runs})
    if "" in ids:
        return "the task family (a record that does not name the version)"
    return ", ".join(f"`{i}`" for i in ids)


def plots(record: dict, out, prefix: str = "generalist") -> None:
    """``<prefix>_profile.png`` (the performance profiles on the named contexts) and ``<prefix>_runs.png``
    (each run's success per context, and the family rho's mean) in ``out``, from a table's record."""
    names, success = record["columns"], record["success"]
    n_named = sum(record["groups"][n] == "named" for n in names)
    profile_plot(success, out / f"{prefix}_profile.png", rng=np.random.default_rng(record["bootstrap_seed"] + 1),
                 title=f"Performance profiles on the {'six' if n_named == 6 else n_named} named contexts",
                 ylabel="fraction of runs x named contexts above tau",
                 keep=lambda j: record["groups"][names[j]] == "named", highlight=generalist_of(record),
                 distinct_colours=True)
    m = np.asarray(success[generalist_of(record)], dtype=float)
    fam = np.asarray(success[FAMILY_NAME], dtype=float)
    labels = [f"{generalist_of(record).removeprefix('learned: ')}, seed {run['seed']}" if generalist_of(record) != GENERALIST
              else f"family PPO, seed {run['seed']}" for run in record["training_runs"]]
    labels.append(f"{FAMILY_NAME}, mean of {len(fam)}")
    runs_plot(np.vstack([m, fam.mean(axis=0, keepdims=True)]), labels, names, out / f"{prefix}_runs.png",
              "Each training run's success rate per context (and the family's fixed rho)")


def make_record(cols, episodes: dict, rows: dict, runs: list, *, command: str, bootstrap_seed: int,
                other_seeds: int, name: str = GENERALIST, everywhere=(), targets_of: str = "generalist") -> dict:
    """A table's record (``generalist.json``) up to its derived figures (:func:`report` adds them): the
    provenance, the columns, the runs and every row's matrices (success, mean return, the peak force felt on
    PoleHeld; the normalised return's place, which :func:`report` fills).  ``name``: the runs' row
    (:func:`evaluate_all`'s); ``everywhere``: the rows of one run on every column; ``targets_of``: whose
    targets :func:`report` measures, issue 24's (``"generalist"``) or issue 38's (``"learners"``,
    :mod:`snake_gym.comparison.learner_targets`)."""
    import time

    from snake_gym.comparison.scores import episode_return, run_outcomes, score_matrices, success
    from snake_gym.provenance import commit, stack

    names = [c.name for c in cols]
    record = {"command": command, "commit": commit(), "stack": stack(), "date": time.strftime("%Y-%m-%d"),
              "columns": names, "groups": {c.name: c.group for c in cols},
              "seeds": {c.name: [c.seeds[0], c.seeds[-1]] for c in cols}, "other_seeds": other_seeds,
              "bootstrap_seed": bootstrap_seed, "runs": {row: len(fs) for row, fs in rows.items()},
              **({"generalist": name, "everywhere": list(everywhere), "targets_of": targets_of}
                 if name != GENERALIST or everywhere or targets_of != "generalist" else {}),
              "training_runs": [{"seed": r["seed"], "trial": r["trial"], "env_id": r.get("env_id") or r["training"].get("env_id"),
                                 "algorithm": r["training"].get("algorithm"),
                                 "steps": r["training"].get("steps"),
                                 "wall_s": r["training"].get("wall_s"), "commit": r["training"].get("commit"),
                                 "model_digest": model_digest(r["model"])} for r in runs],
              "success": {row: m.tolist() for row, m in score_matrices(cols, episodes, rows, success).items()},
              "outcomes": run_outcomes(cols, episodes, rows),
              "mean_return": {row: m.tolist() for row, m in
                              score_matrices(cols, episodes, rows, episode_return).items()},
              "normalised_return_named": {}}
    if "PoleHeld" in names:
        held = names.index("PoleHeld")
        peak = score_matrices(cols, episodes, rows, lambda r: r.peak_hold_force_n)
        record["peak_hold_force_n_poleheld"] = {row: m[:, held].tolist() for row, m in peak.items()
                                                if not np.isnan(m[:, held]).any()}
    return record


# -------------------------------------------------------------------------------------------- shipping
#: How ``ship`` picked the run it shipped before the validation split (issue 35), in the shipped metadata's
#: words: it read the evaluation seeds, which no choice reads now (:data:`snake_gym.comparison.validation.SHIP_RULE`).
#: The committed ``models/family_ppo`` was chosen by it; :func:`run_headlines` and :func:`median_of` read it back.
EVALUATION_SEED_RULE = ("the run of the median aggregate score over the training runs: mean success over the named "
             "contexts, the mean normalised return breaking ties (scripts/generalist.py ship)")


def run_headlines(record: dict) -> list[dict]:
    """Each training run's headline figures from a table's record: its mean success over the named contexts,
    its mean normalised return, and its mean success in every group."""
    success = np.asarray(record["success"][generalist_of(record)], dtype=float)
    normalised = np.asarray(record["normalised_return_named"][generalist_of(record)], dtype=float)
    col_groups = record["groups"]
    named = indices(col_groups, "named")
    return [{"seed": r["seed"], "trial": r["trial"], "success_named": float(success[i, named].mean()),
             "normalised_return_named": float(normalised[i].mean()),
             **{g: float(np.mean(success[i, indices(col_groups, g)])) for g in GROUPS if g in col_groups.values()}}
            for i, r in enumerate(record["training_runs"])]


def median_of(headlines: list[dict]) -> int:
    """The index of the run :data:`EVALUATION_SEED_RULE` shipped (:func:`snake_gym.comparison.scores.median_run`)."""
    from snake_gym.comparison.scores import median_run

    return median_run([h["success_named"] for h in headlines], [h["normalised_return_named"] for h in headlines])


def same_runs(runs: list, record: dict) -> bool:
    """Whether ``runs`` (:func:`snake_gym.comparison.runs.training_runs`) are the runs (and models) a table's
    record was made from."""
    recorded = record["training_runs"]
    return [(r["seed"], r["trial"]) for r in runs] == [(r["seed"], r["trial"]) for r in recorded] and all(
        "model_digest" not in e or e["model_digest"] == model_digest(r["model"]) for r, e in zip(runs, recorded))


# ----------------------------------------------------------------------------------------- the held-out tasks
def evaluate_held_out(runs, selection: dict, tasks, seeds, *, journals, workers: int) -> tuple[dict, list, list]:
    """``(episodes, learned, others)``: the training ``runs``, the family rho's selection winners, each task's
    grid-tuned best fixed rho and the paper's three on the held-out ``tasks`` (journalled in ``journals``), and
    the names of the runs and of the baselines."""
    import hashlib

    from baselines import best_fixed_offsets

    # The journals' labels name what changes their fingerprint (seeds, tasks), so that a rerun with other
    # options journals apart rather than meeting another evaluation's journal.
    which = f"{len(seeds)}-" + hashlib.sha256(" ".join(t.name for t in tasks).encode()).hexdigest()[:8]
    where = {"folder": journals, "workers": workers}
    episodes: dict[tuple[str, str], list] = {}
    for run in runs:
        add_episodes(episodes, journalled(f"held-out-learned-seed{run['seed']}-{which}",
                                          {run_name(run["seed"]): learned_run(run)}, tasks, seeds,
                                          extra=model_digest(run["model"]), **where))
    others = {f"{FAMILY_NAME}: {name}": policy for name, policy in point_policies(family_points(selection)).items()}
    others["best fixed rho (per task grid)"] = best_fixed_offsets  # a factory: the task's own grid winner
    others.update({name: make() for name, make in PAPER_BASELINES.items()})
    policies = hashlib.sha256(" ".join(sorted(others)).encode()).hexdigest()[:8]
    add_episodes(episodes, journalled(f"held-out-baselines-{which}-{policies}", others, tasks, seeds, **where))
    return episodes, [run_name(run["seed"]) for run in runs], list(others)


def held_out_rows(episodes: dict, policies, tasks) -> dict:
    """``{policy: {task: {"success", "mean_return"}}}``: each policy's means over its episodes on each task."""
    return {p: {t.name: {"success": float(np.mean([e.success for e in episodes[(p, t.name)]])),
                         "mean_return": float(np.mean([e.episode_return for e in episodes[(p, t.name)]]))}
                for t in tasks} for p in policies}


def held_out_lines(rows: dict, learned: list, tasks, seeds, n_runs: int) -> list[str]:
    """The held-out table as Markdown lines (without the line of its provenance)."""
    lines = ["# The generalist on tasks it never trained on: inside a pipe", "",
             f"{n_runs} training runs of `{snake_gym.FAMILY_ID}` (poles only) and the fixed baselines, "
             f"{len(seeds)} evaluation seeds per task (from {seeds[0]}); success rate, mean return in brackets. "
             "The family rho's rows are its selection runs' winners (each chosen on poles); the per-task grid's "
             "best fixed rho was tuned on each pipe task itself (`baselines/fixed_offsets.json`).", "",
             "| policy | " + " | ".join(t.name for t in tasks) + " |", "|---|" + "---|" * len(tasks)]
    for policy, cells in rows.items():
        lines.append(f"| {policy} | " + " | ".join(f"{c['success']:.2f} ({c['mean_return']:.0f})"
                                                    for c in cells.values()) + " |")
    success = np.array([[rows[p][t.name]["success"] for t in tasks] for p in learned])
    return lines + ["", f"The runs: mean success {success.mean():.2f} over the tasks (per run "
                    f"{', '.join(f'{v:.2f}' for v in success.mean(axis=1))}).", ""]


def kind_counts(split: str, draws: int, rng) -> dict[str, int]:
    """How many of ``draws`` contexts of the family's ``split`` (drawn from ``rng``, as an environment draws
    them) are of each kind (``"pole widening from 5 cm by >= 5 cm"``, ...): how much of the training the named
    contexts' kinds get."""
    import collections

    from snake_gym.envs.context import FAMILY_SPLITS

    counts = collections.Counter()
    for _ in range(draws):
        context = FAMILY_SPLITS[split].sample(rng)
        kind = context.kind
        if context.changes:
            first, last = context.diameters[0], context.diameters[-1]
            kind += " widening" if last > first else " narrowing"
            if last > first and round(first, 4) == 0.05:
                kind += " from 5 cm" + (" by >= 5 cm" if last - first >= 0.05 - 1e-9 else "")
        counts[kind] += 1
    return counts
