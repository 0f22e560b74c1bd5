"""A sweep's merged tables: ``trials.csv``, the evaluation's files for its policies (:mod:`snake_gym.report`),
``fixed_offsets.json`` for its grid, ``summary.md``."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

from snake_gym.atomic_files import write_text
from snake_gym.provenance import commit
from snake_gym.sweep.store import _record_from_json
from snake_gym.sweep.trials import kind_of, policy_label, trial_id


#: The columns of ``trials.csv``.
TRIAL_COLUMNS = ["trial", "kind", "status", "attempts", "task", "policy", "algo", "seed", "steps", "overrides",
                 "phase_reference", "rho_a", "rho_phi", "episodes", "mean_return", "success_rate", "wall_s", "host",
                 "error"]
def _trial_row(entry: dict) -> dict:
    c = entry["config"]
    records = entry.get("records") or []
    n = len(records)
    row = dict.fromkeys(TRIAL_COLUMNS, "")
    row.update({"trial": entry["id"], "kind": c["kind"], "status": entry["status"], "attempts": entry["attempts"],
                "task": c["env_id"].split("/")[-1], "policy": policy_label(c), **kind_of(c).row(c), "episodes": n,
                "mean_return": sum(r["episode_return"] for r in records) / n if n else math.nan,
                "success_rate": sum(bool(r["success"]) for r in records) / n if n else math.nan,
                "wall_s": entry.get("wall_s", ""), "host": entry.get("host", ""),
                "error": (entry["errors"][-1]["error"].splitlines()[0] if entry.get("errors")
                          and entry["status"] != "done" else "")})
    return row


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
    policy_entries = [entries[t] for t in ids if t in entries and kind_of(entries[t]["config"]).policy
                      and entries[t]["status"] == "done"]
    summary, names, tasks = {}, [], []
    if policy_entries:
        by_task = {}  # a record's task: the trial's, or (validation trials) the part it played
        for e in policy_entries:
            for part in e.get("record_tasks") or [e["config"]["env_id"].split("/")[-1]]:
                by_task.setdefault(part, e["config"]["env_id"])
            name = policy_label(e["config"])
            if name not in names:
                names.append(name)
        tasks = [Task(part, env_id) for part, env_id in by_task.items()]
        results, extra = [], {"trial": [], "training_seed": []}
        for e in policy_entries:
            parts = e.get("record_tasks") or [e["config"]["env_id"].split("/")[-1]] * len(e["records"])
            for rec, part in zip(e["records"], parts):
                results.append(EpisodeResult(policy_label(e["config"]), part, _record_from_json(rec)))
                extra["trial"].append(e["id"])
                extra["training_seed"].append(e["config"].get("seed", ""))
        summary = {name: {task.name: summarize([r.record for r in results if r.policy == name
                                                and r.task == task.name]) for task in tasks} for name in names}
        seeds_per = {}
        for e in policy_entries:
            if e["config"]["kind"] == "train":
                seeds_per.setdefault(policy_label(e["config"]), set()).add(e["config"]["seed"])
        n_eval = max(e["config"]["eval_episodes"] for e in policy_entries)
        if all(e["config"].get("eval_split") == "validation" for e in policy_entries):
            from snake_gym.evaluation import validation_seeds

            episodes = (f"the validation episodes (seeds {validation_seeds(1)[0]}-{validation_seeds(n_eval)[-1]}, "
                        "the family's validation split), a trained policy's pooled over its training seeds")
        else:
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
    from baselines import grid_winners
    from snake_gym.control_loop import PHASE_REFERENCES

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
                                 for ref in PHASE_REFERENCES
                                 if any(e["config"]["phase_reference"] == ref for e in grid_entries)}},
            "tasks": {task: {**dict(zip(("best", "most_successful"), grid_winners(rows))), "grid": rows}
                      for task, rows in tasks.items()}}
