"""The fixed baselines' comparison over runs (``scripts/fixed_baselines.py table``): its columns, episodes and
record (``docs/evaluation/fixed_baselines.json``), and the report and profile made from that record.

The record holds every row's ``runs x columns`` matrices and each run's per-seed successes (``outcomes``);
:func:`report` derives the aggregates, the normalised return's, the probabilities of improvement (with their
ceilings) and the paired verdicts over runs (:data:`FIXED_PAIRS`) from them, so a committed record's derived
numbers can be made again from it.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np

import snake_gym
from baselines.selection import point_name, spread_text, winners_spread
from snake_gym.comparison.columns import SPLITS, columns
from baselines import SCHEDULED_NAME
from snake_gym.comparison.names import FAMILY_NAME, GENERALIST, PER_TASK_NAME, headline_generalist
from snake_gym.comparison.paired import paired_runs_lines
from snake_gym.comparison.plots import profile_plot
from snake_gym.comparison.runs import (
    add_episodes,
    evaluation_fingerprint,
    family_points,
    fixed_rows,
    own_rows,
    per_task_points,
    point_policies,
    runs_row,
)
from snake_gym.comparison.scores import (
    episode_return,
    grid_worst,
    normalised_named,
    run_outcomes,
    score_matrices,
    success,
)
from snake_gym.comparison.tables import (
    group_table,
    improvement_table,
    normalised_table,
    spread_table,
)
from snake_gym.evaluation import EpisodeJournal, evaluate
from snake_gym.provenance import commit, describe, stack
from snake_gym.stats import wilson

#: The family's splits the table covers (the per-task rho, told its task, has no entry there).
TEST_SPLITS = SPLITS[1:]
#: The groups of the aggregate table, in its order.
TABLE_GROUPS = ("named", "named x2", *TEST_SPLITS)
#: The paired comparisons over runs of the report, ``(policy, baseline)``, on each named context: how much the
#: single rho loses against being told the task; the paper's IV-A, the scheduled rho (its fits the runs) and
#: the generalists (the headline's, :func:`~snake_gym.comparison.names.headline_generalist`, and the one shipped
#: first, whose rows the committed tables have) against the single rho; the generalists against the scheduled
#: rho.  A pair whose policy is not in the table is left out.
FIXED_PAIRS = ((FAMILY_NAME, PER_TASK_NAME), ("IV-A curvature compliance", FAMILY_NAME), (SCHEDULED_NAME, FAMILY_NAME),
               *dict.fromkeys((g, b) for g in dict.fromkeys((headline_generalist(), GENERALIST))
                              for b in (FAMILY_NAME, SCHEDULED_NAME)))


def fixed_columns(contexts, seeds: int, test_seeds: int):
    """The table's columns: each named context and each at twice its duration on ``seeds`` seeds, then the
    family's three test splits (:data:`TEST_SPLITS`) on ``test_seeds`` draws."""
    return columns(contexts, named_seeds=seeds, variants=("named x2",), variant_seeds=seeds, splits=TEST_SPLITS,
                   split_seeds=test_seeds)


def group_of(name: str) -> str:
    """The group of a column of this table by its name (the record keeps the names only)."""
    return "named x2" if name.endswith(" x2") else name if name in SPLITS else "named"


def evaluate_table(cols, selection: dict, others: dict, workers: int, started_s: float,
                   scheduled: dict | None = None, known: dict | None = None, journals=None) -> tuple[dict, dict]:
    """``(episodes, rows)``: the family rho's winners and ``others`` (policies of one run) on every column, the
    per-task rho's winners on their own contexts' (``selection``: ``baselines/fixed_selection.json``), and
    the scheduled rho's fits (``scheduled``: ``{name: law}``, each fit a run of its row, on every column); the
    progress lines give the time since ``started_s`` (:func:`time.perf_counter`, s).  ``known``: ``{row:
    [column names]}``, cells another record holds (:func:`known_cells`), whose episodes are not played: a
    policy plays a column only where some row's run needs it there.  ``journals``: a folder for the episodes'
    journals (:func:`journal_path`), so that an interrupted table resumes; none by default."""
    everywhere, rows = table_rows(selection, others, scheduled)
    needed = needed_cells(cols, rows, known or {})
    episodes: dict[tuple[str, str], list] = {}
    for seeds_kind in sorted({len(c.seeds) for c in cols}):
        mine = [c for c in cols if len(c.seeds) == seeds_kind]
        played = _play(everywhere, mine, needed, workers, episodes, journals)
        if played:
            print(f"evaluated {played} policies on {len(mine)} columns ({time.perf_counter() - started_s:.0f} s)",
                  flush=True)
    for context, points in per_task_points(selection).items():
        _play(point_policies(points, context), [c for c in cols if c.context == context], needed, workers, episodes,
              journals)
    print(f"evaluated the per-task winners ({time.perf_counter() - started_s:.0f} s)", flush=True)
    return episodes, rows


def journal_path(folder, policies: dict, tasks, seeds) -> tuple[Path, dict]:
    """``(path, fingerprint)`` of the journal of one :func:`evaluate` of the table: what its episodes depend on
    (:func:`snake_gym.comparison.runs.evaluation_fingerprint`: the policies as they compute, the learned ones by
    their files' bytes, the tasks, the seeds, the package's source), and a file under ``folder`` named by that
    fingerprint's digest, so that another evaluation never meets it."""
    fingerprint = evaluation_fingerprint(policies, tasks, seeds, 0, Path(snake_gym.__file__).resolve().parents[1])
    digest = hashlib.sha256(json.dumps(fingerprint, sort_keys=True, default=str).encode()).hexdigest()[:16]
    return Path(folder) / f"fixed-{digest}.journal", fingerprint


def table_rows(selection: dict, others: dict, scheduled: dict | None = None) -> tuple[dict, dict]:
    """``(everywhere, rows)``: the policies played on every column (the family rho's winners, ``others``, the
    scheduled rho's fits) by name, and the table's rows (:mod:`snake_gym.comparison.runs`)."""
    scheduled = dict(scheduled or {})
    everywhere = point_policies(family_points(selection)) | others | scheduled
    rows = fixed_rows(selection) | own_rows(others)
    if scheduled:
        rows[SCHEDULED_NAME] = runs_row(list(scheduled))
    return everywhere, rows


def table_policies(selection: dict, others: dict, scheduled: dict | None = None) -> dict:
    """Every policy of the table by name: :func:`table_rows`'s ``everywhere`` and the per-task winners."""
    out = table_rows(selection, others, scheduled)[0]
    for context, points in per_task_points(selection).items():
        out |= point_policies(points, context)
    return out


def needed_cells(cols, rows: dict, known: dict) -> set[tuple[str, str]]:
    """``{(policy, column name)}`` some run of ``rows`` needs played: every cell outside ``known`` (``{row:
    [column names]}``)."""
    out = set()
    for row, run_policies in rows.items():
        for c in cols:
            if c.name in known.get(row, ()):
                continue
            out.update((p, c.name) for p in (f(c.name, c.context) for f in run_policies) if p is not None)
    return out


def _play(policies: dict, cols, needed: set, workers: int, episodes: dict, journals=None) -> int:
    """Play ``policies`` on ``cols`` (columns of one number of seeds) where ``needed``, into ``episodes``: one
    :func:`evaluate` per set of policies a column needs (one call when every column needs them all), through a
    journal of its own under ``journals`` if given; the number of distinct policies played."""
    groups: dict[tuple, list] = {}
    for c in cols:
        names = tuple(n for n in policies if (n, c.name) in needed)
        if names:
            groups.setdefault(names, []).append(c)
    for names, mine in groups.items():
        chosen, tasks, seeds = {n: policies[n] for n in names}, [c.task for c in mine], list(mine[0].seeds)
        if journals is None:
            add_episodes(episodes, evaluate(chosen, tasks, seeds, n_workers=workers))
            continue
        path, fingerprint = journal_path(journals, chosen, tasks, seeds)
        with EpisodeJournal(path, fingerprint) as journal:
            if journal.entries:
                print(f"resuming: {len(journal.entries)} episodes from {path}", flush=True)
            add_episodes(episodes, evaluate(chosen, tasks, seeds, n_workers=workers, journal=journal))
    return len({n for names in groups for n in names})


#: What must be the same in two records' stacks (:func:`snake_gym.provenance.stack`) for one to take the
#: other's episodes: every field but the platform's kernel build line (figures depend on the machine and the
#: release, so the CPU, the BLAS kernels and the versions count).
SAME_STACK = ("python", "packages", "blas", "numpy_simd", "torch_cpu_capability", "cpu")


def known_cells(old: dict, cols, rows: dict, selection: dict, now_stack: dict) -> dict[str, list[str]]:
    """``{row: [column names]}``: the cells of ``old`` (a record of this table) that a table of ``cols`` and
    ``rows`` can take instead of playing them: a row of ``old`` with as many runs, and for the two fixed rows
    the same selection winners; a column of ``old`` on the same seeds.  A row is trusted by its name
    otherwise (the paper's controllers, a learned policy's folder name, a fit's number), which is why
    :func:`spot_check` plays one cell of each such row again.

    Raises:
        SystemExit: ``old`` was made on another stack than ``now_stack`` (its fields :data:`SAME_STACK`).
    """
    was = old["stack"]
    differ = [k for k in SAME_STACK if _same_form(k, was.get(k), was) != _same_form(k, now_stack.get(k), was)]
    if differ:
        raise SystemExit(f"the record to extend was made on another stack ({', '.join(differ)} differ): its "
                         "episodes may not be what this machine gives; run the table whole")
    winners = {FAMILY_NAME: [point_name(p) for p in family_points(selection)],
               PER_TASK_NAME: {n: [point_name(p) for p in ps] for n, ps in per_task_points(selection).items()}}
    seeds = {c.name: [c.seeds[0], c.seeds[-1]] for c in cols}
    out = {}
    for row, run_policies in rows.items():
        if old["runs"].get(row) != len(run_policies):
            continue
        if row == FAMILY_NAME and old["winners"].get(row) != winners[row]:
            continue
        if row == PER_TASK_NAME and any(old["winners"].get(row, {}).get(n) != ws for n, ws in winners[row].items()):
            continue
        names = [c.name for c in cols if old["seeds"].get(c.name) == seeds[c.name]]
        if names:
            out[row] = names
    return out


def _same_form(key: str, value, old: dict):
    """A stack field as compared with the ``old`` record's: the BLAS libraries in no particular order (the order
    they were loaded in), and only the packages ``old`` recorded (a package :data:`snake_gym.provenance.PACKAGES`
    names since, such as sb3-contrib, was not recorded, not different)."""
    if key == "blas" and value:
        return sorted(value, key=lambda b: json.dumps(b, sort_keys=True))
    if key == "packages" and isinstance(value, dict) and isinstance(old.get("packages"), dict):
        return {name: value.get(name) for name in old["packages"]}
    return value


def spot_check(old: dict, known: dict, cols, rows: dict, policies: dict, workers: int) -> dict[str, str]:
    """Play each known row's first run on its first known column again and compare it with ``old``: its
    successes seed by seed and its mean return, to the last bit.  ``policies``: every policy of the table by
    name.  Returns ``{row: column}`` checked.

    Raises:
        SystemExit: a replayed cell differs (the physics, a policy or the stack is not what made ``old``)."""
    checks = {}
    for row, names in known.items():
        c = next(c for c in cols if c.name == names[0])
        policy = rows[row][0](c.name, c.context)
        if policy is not None:
            checks[row] = (c, policy)
    episodes: dict = {}
    for c in {id(c): c for c, _ in checks.values()}.values():
        mine = {p: policies[p] for row, (cc, p) in checks.items() if cc is c}
        add_episodes(episodes, evaluate(mine, [c.task], list(c.seeds), n_workers=workers))
    for row, (c, policy) in checks.items():
        records = sorted(episodes[(policy, c.name)], key=lambda r: r.seed)
        j = old["columns"].index(c.name)
        was = old["outcomes"][row][c.name]
        got_return = float(np.mean([r.episode_return for r in records]))
        if ([r.seed for r in records] != was["seeds"] or [float(r.success) for r in records] != was["runs"][0]
                or got_return != old["mean_return"][row][0][j]):
            raise SystemExit(f"{row!r} on {c.name!r}: played again, it is not what the record to extend holds "
                             f"(mean return {got_return!r} against {old['mean_return'][row][0][j]!r}); the physics, "
                             "the policy or the stack changed: run the table whole")
    return {row: c.name for row, (c, _) in checks.items()}


def merge_known(record: dict, old: dict, known: dict) -> dict:
    """``record`` (:func:`make_record`, its ``known`` cells unplayed) with those cells taken from ``old``: the
    success and mean return of every run, and the runs' successes seed by seed, each row's columns in the
    table's order."""
    for row, names in known.items():
        for name in names:
            j, k = record["columns"].index(name), old["columns"].index(name)
            for metric in ("success", "mean_return"):
                for i, run in enumerate(record[metric][row]):
                    run[j] = old[metric][row][i][k]
        mine = record["outcomes"].get(row, {})
        taken = {name: old["outcomes"][row][name] for name in names if name in old["outcomes"].get(row, {})}
        record["outcomes"][row] = {n: (mine | taken)[n] for n in record["columns"] if n in mine or n in taken}
    return record


def scheduled_runs(folder) -> dict:
    """``{"scheduled rho: fit <k>": law}``: each finished fit's law under ``folder``
    (:func:`baselines.schedule_fit.fit_records`), none if there is none."""
    from baselines.schedule_fit import fit_records, final_law

    return {f"{SCHEDULED_NAME}: fit {r['config']['fit']}": final_law(r) for r in fit_records(folder)}


def make_record(cols, episodes: dict, rows: dict, selection: dict, *, command: str, bootstrap_seed: int,
                learned: dict | None = None) -> dict:
    """The table's record up to its derived figures (:func:`report` adds them): provenance, columns, runs,
    matrices, each run's successes seed by seed, the winners (and the place of the normalised return, which
    :func:`report` fills); ``learned``: ``{row: what it was trained on}`` (:func:`snake_gym.learned.trained_on`)."""
    names = [c.name for c in cols]
    returns = {row: m.tolist() for row, m in score_matrices(cols, episodes, rows, episode_return).items()}
    return {"command": command, "commit": commit(), "stack": stack(), "date": time.strftime("%Y-%m-%d"),
            "columns": names, "seeds": {c.name: [c.seeds[0], c.seeds[-1]] for c in cols},
            "bootstrap_seed": bootstrap_seed, "runs": {name: len(fs) for name, fs in rows.items()},
            "success": {row: m.tolist() for row, m in score_matrices(cols, episodes, rows, success).items()},
            "outcomes": run_outcomes(cols, episodes, rows), "learned": dict(learned or {}),
            "mean_return": returns,
            "normalised_return_named": {},
            "winners": {FAMILY_NAME: [point_name(p) for p in family_points(selection)],
                        PER_TASK_NAME: {n: [point_name(p) for p in ps] for n, ps in per_task_points(selection).items()}}}


def report(record: dict, tuned: dict, wall_s: float) -> list[str]:
    """The aggregate tables as Markdown lines, from a record (:func:`make_record`); sets its
    ``normalised_return_named`` (``tuned``: ``baselines/fixed_offsets.json``) and adds its ``summary``."""
    rng = np.random.default_rng(record["bootstrap_seed"])
    success = {row: np.asarray(m, dtype=float) for row, m in record["success"].items()}
    col_groups = [group_of(n) for n in record["columns"]]
    normalised = normalised_named(record["mean_return"], record["columns"], col_groups, tuned,
                                  grid_worst(record, tuned, col_groups))
    record["normalised_return_named"] = {row: m.tolist() for row, m in normalised.items()}
    seeds = list(record["seeds"].values())
    summary = {}
    lines = ["# Fixed baselines over runs", "",
             f"Made by `{record['command']}` at {record['commit'][:12]} on {record['date']} "
             f"({wall_s:.0f} s), on {describe(record['stack'])}.", *extension_lines(record), "",
             "Success rate per `runs x contexts` (a run: one selection of a fixed baseline; the paper's "
             "controllers are not selected, and each shipped learned policy is one training run, so they have "
             "one run and a point interval), with 95 % stratified "
             "bootstrap intervals over runs (`snake_gym.stats`). Evaluation seeds "
             f"{seeds[0][0]}-{seeds[0][-1]} on each named context and at twice its duration, "
             f"{seeds[-1][0]}-{seeds[-1][-1]} on each test split; every selection seed is below 100000. "
             "The per-task fixed rho is told its task, so it has no entry on the test splits.", ""]
    groups = [g for g in TABLE_GROUPS if g in col_groups]  # a record made before test_pipe has no such column
    lines += group_table(success, col_groups, groups, record["runs"], rng=rng, summary=summary,
                         first="baseline", labels=[f"success, {g} (IQM; mean)" for g in groups], missing="n/a")
    n_named = sum(g == "named" for g in col_groups)
    lines += ["", f"Normalised return on the {n_named} named contexts (0: the grid's worst point there, 1: the per-task "
              "fixed rho's first selection), IQM and mean with the same intervals:", ""]
    lines += normalised_table(normalised, rng=rng, summary=summary, first="baseline")
    lines += ["", f"Probability that the {FAMILY_NAME} improves on each other baseline in success rate, over "
              "the named contexts, with its 95 % stratified bootstrap interval:", ""]
    lines += improvement_table(success, FAMILY_NAME, col_groups, ("named", "named x2"), rng=rng, summary=summary,
                               labels=["P(family > it), named", "P(family > it), named x2"], ceiling=True)
    lines += ["", "The ceiling is the most any policy could score against that row (one at 100 % on every "
              "run and context, `snake_gym.stats.improvement_ceiling`): where the row succeeds always on a "
              "context, a tie counts one half.", ""]
    lines += ["Success rate per context (mean over runs; in brackets the lowest and highest run):", ""]
    lines += spread_table(success, record["columns"])
    lines += ["", *paired_lines(record)]
    learned = record.get("learned") or {}
    if learned:
        lines += ["", "## Learned policies", "", *(f"- `{name}`: {text}." for name, text in learned.items())]
    record["summary"] = summary
    return lines


def extension_lines(record: dict) -> list[str]:
    """The caption's lines for a record made by ``table --extend``: which cells it took from which record, and
    the cell of each row played again to check them (none for a record made whole)."""
    if not record.get("extends"):
        return []
    taken = record["taken"]
    base = record["extends"][-1]
    by_columns: dict[tuple, list] = {}
    for row, names in taken["cells"].items():
        by_columns.setdefault(tuple(names), []).append(row)
    parts = [f"{', '.join(f'`{c}`' for c in names)} of {len(rows)} rows" for names, rows in by_columns.items()]
    return ["", f"It extends the record made by `{base['command']}` at {base['commit'][:12]} on {base['date']} "
            f"({base['wall_s']:.0f} s) on the same stack, whose episodes it took rather than play them again: "
            f"{'; '.join(parts)}.  One cell of each of those rows was played again and gave the record's "
            f"successes seed by seed and its mean return to the last bit ({len(taken['checked'])} rows); the "
            "other cells were played here."]


def markdown(record: dict, selection: dict, tuned: dict, wall_s: float) -> str:
    """``docs/evaluation/fixed_baselines.md`` from a record (:func:`make_record`): the :func:`report`, the
    selections' table of ``selection`` (``baselines/fixed_selection.json``, cut to the record's named contexts)
    and the grid's agreement of ``tuned`` (``baselines/fixed_offsets.json``).  Sets the record's derived
    figures, as :func:`report` does."""
    lines = report(record, tuned, wall_s)
    named = [c for c in record["columns"] if group_of(c) == "named"]
    lines += ["", "The selections (`baselines/fixed_selection.json`): each run's winner and its budget.", "",
              *selection_lines(selection_for(selection, named)), "", grid_agreement(tuned), ""]
    return "\n".join(lines) + "\n"


def paired_lines(record: dict) -> list[str]:
    """The paired verdicts over runs of :data:`FIXED_PAIRS` on the named contexts, as Markdown lines
    (:func:`~snake_gym.comparison.paired.paired_runs_lines`; sets ``record["paired"]``)."""
    return paired_runs_lines(record, FIXED_PAIRS, [n for n in record["columns"] if group_of(n) == "named"])


def selection_lines(selection: dict) -> list[str]:
    """The selections' table: each run's winner and its budget."""
    lines = ["| baseline | run | searched | budget (points x episodes) | winner | its success, return |",
             "|---|---|---|---|---|---|"]
    named = [(FAMILY_NAME, run) for run in selection["family"]["runs"]]
    named += [(f"{PER_TASK_NAME}: {env_id.split('/')[1]}", run) for env_id, entry in selection["per_task"].items()
              for run in entry["runs"]]
    for name, run in named:
        b, w = run["budget"], run["winner"]
        lines.append(f"| {name} | {run['run']} | {run['searched']} | {b['points']} x {b['episodes_per_point']} = "
                     f"{b['episodes']} | {point_name(w)} | {w['success_rate']:.2f}, {w['mean_return']:.1f} |")
    spreads = [(FAMILY_NAME, selection["family"])] + [
        (f"{PER_TASK_NAME}: {env_id.split('/')[1]}", e) for env_id, e in selection["per_task"].items()]
    lines += ["", "The winners' spread over runs:", ""]
    lines += [f"- {name}: {spread_text(winners_spread(entry['runs']))}" for name, entry in spreads if entry["runs"]]
    return lines


def grid_agreement(tuned: dict) -> str:
    """Per named context, the grid point of the highest mean return against the most successful one (the
    shipped grid search's rows, ``tuned``): does the return rank as success does?"""
    lines = ["## Does the return rank as success does?", "",
             f"The grid search (`baselines/fixed_offsets.json`: {len(tuned['seeds'])} seeds per point, "
             f"{tuned['seeds'][0]}-{tuned['seeds'][-1]}): on each named context the point of the highest mean "
             "return, and the most successful point with its 95 % Wilson interval; the reward agrees with success "
             "when the first's success rate lies in the second's interval.", "",
             "| context | highest return: point, return, success | most successful: point, success [interval], "
             "return | agrees |", "|---|---|---|---|"]
    for env_id, entry in tuned["tasks"].items():
        best, most = entry["best"], entry["most_successful"]
        low, high = wilson(sum(most["successes"]), len(most["successes"]))
        agrees = low - 1e-12 <= best["success_rate"] <= high + 1e-12
        lines.append(f"| {env_id.split('/')[1]} | {point_name(best)}, {best['mean_return']:.1f}, "
                     f"{best['success_rate']:.2f} | {point_name(most)}, {most['success_rate']:.2f} "
                     f"[{low:.2f}, {high:.2f}], {most['mean_return']:.1f} | {'yes' if agrees else 'NO'} |")
    lines += ["", "Every grid point, return and success side by side:", ""]
    tasks = list(tuned["tasks"])
    lines += ["| point | " + " | ".join(t.split("/")[1] for t in tasks) + " |", "|---|" + "---|" * len(tasks)]
    for k, row in enumerate(tuned["tasks"][tasks[0]]["grid"]):
        cells = [f"{tuned['tasks'][t]['grid'][k]['mean_return']:.0f}, {tuned['tasks'][t]['grid'][k]['success_rate']:.2f}"
                 for t in tasks]
        lines.append(f"| {point_name(row)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def profile(record: dict, path) -> None:
    """``fixed_baselines_profile.png``: each baseline's performance profile of success rates over its
    ``runs x contexts`` (the contexts it has an entry on: the per-task rho has none on the test splits), with a
    95 % stratified bootstrap band."""
    profile_plot(record["success"], path, rng=np.random.default_rng(record["bootstrap_seed"] + 1),
                 title=f"Performance profiles over {len(record['columns'])} contexts (named, x2, test splits)",
                 ylabel="fraction of runs x contexts above tau")


def selection_for(selection: dict, contexts) -> dict:
    """``selection`` (``baselines/fixed_selection.json``) with its per-task entries cut to ``contexts`` (named
    contexts)."""
    ids = {snake_gym.task_id(name) for name in contexts}
    return {**selection, "per_task": {k: v for k, v in selection["per_task"].items() if k in ids}}
