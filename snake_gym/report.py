"""The evaluation's tables and plots, shared by ``scripts/evaluate.py`` and the sweeps of
:mod:`snake_gym.sweep`: a Markdown table per task, ``episodes.csv``, ``summary.csv`` and ``summary.json``, and
the bar chart of return, success and climb speed, all from :func:`snake_gym.evaluation.summarize` cells
(``summary[policy][task]``) and written whole or not at all (:mod:`snake_gym.atomic_files`).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from snake_gym.atomic_files import open_replacing, save_figure, write_text
from snake_gym.evaluation import METRICS, evaluation_seeds

#: The task whose tables add the hand's columns.
HELD = "PoleHeld-v0"
#: Columns of the printed table: (metric, header, scale, digits); the held task adds HELD_COLUMNS.
COLUMNS = [("return", "return", 1, 1), ("success", "success %", 100, 0), ("fell", "fell %", 100, 0),
           ("climb speed", "climb (cm/s)", 100, 2), ("time to success", "to success (s)", 1, 1),
           ("energy per metre", "energy/m (N²m s)", 1, 0), ("peak motor torque", "peak torque (N m)", 1, 2)]
HELD_COLUMNS = [("peak hold force", "hand force (N)", 1, 0), ("peak hold torque", "hand torque (N m)", 1, 2),
                ("peak grip slip", "grip slip (mm)", 1000, 2),
                ("climb after release", "climb after release (cm)", 100, 1)]


def fmt(cell: dict, scale: float, digits: int) -> str:
    """A summary cell as ``mean [low, high]`` times ``scale`` to ``digits`` decimals, ``-`` where it is empty."""
    if cell["n"] == 0 or math.isnan(cell["mean"]):
        return "-"
    m, lo, hi = (cell[k] * scale for k in ("mean", "low", "high"))
    return f"{m:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def markdown_tables(summary: dict, names, tasks, n_seeds: int, episodes: str | None = None) -> str:
    """One Markdown table per task (:data:`COLUMNS`, and :data:`HELD_COLUMNS` on PoleHeld), a row per policy
    of ``names``, from :func:`~snake_gym.evaluation.summarize` cells ``summary[policy][task.name]``.  The
    opening line says what a cell is over: ``episodes`` (words), by default ``n_seeds`` episodes on the
    evaluation seeds."""
    if episodes is None:
        episodes = (f"{n_seeds} episodes per cell (evaluation seeds {evaluation_seeds(1)[0]}-"
                    f"{evaluation_seeds(n_seeds)[-1]})")
    lines = [f"Mean [95 % bootstrap interval] over {episodes}; IQM: interquartile mean of the return; "
             "time to success and energy per metre over the episodes that succeeded or climbed.\n"]
    for task in tasks:
        cols = COLUMNS + (HELD_COLUMNS if task.name == HELD else [])
        lines.append(f"\n### {task.name}\n")
        lines.append("| policy | " + " | ".join(h for _, h, _, _ in cols[:1]) + " | IQM | "
                     + " | ".join(h for _, h, _, _ in cols[1:]) + " |")
        lines.append("|---" * (len(cols) + 2) + "|")
        for name in names:
            s = summary[name][task.name]
            cells = [fmt(s[m], sc, d) for m, _, sc, d in cols]
            r = s["return"]
            iqm = f"{r['iqm']:.1f}"
            lines.append(f"| {name} | {cells[0]} | {iqm} | " + " | ".join(cells[1:]) + " |")
    return "\n".join(lines) + "\n"


def write_files(out: Path, results, summary: dict, names, tasks, meta: dict, extra: dict | None = None) -> None:
    """``episodes.csv`` (a row per :class:`~snake_gym.evaluation.EpisodeResult` of ``results``, with the
    columns of ``extra``, ``{column: values parallel to results}``, at the end), ``summary.csv`` (a row per
    policy, task and metric) and ``summary.json`` (``meta`` and the summary) in ``out``, each written whole
    or not at all."""
    extra = extra or {}
    with open_replacing(out / "episodes.csv", newline="") as f:
        writer = csv.writer(f)
        fields = [m[1] for m in METRICS]
        writer.writerow(["policy", "task", "seed", "steps", *fields, *extra])
        for i, r in enumerate(results):
            rec = r.record
            writer.writerow([r.policy, r.task, rec.seed, rec.steps, *(getattr(rec, k) for k in fields),
                             *(values[i] for values in extra.values())])
    with open_replacing(out / "summary.csv", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["policy", "task", "metric", "unit", "mean", "low", "high", "n", "episodes"])
        for name in names:
            for task in tasks:
                s = summary[name][task.name]
                for metric, _, unit in METRICS:
                    c = s[metric]
                    writer.writerow([name, task.name, metric, unit, c["mean"], c["low"], c["high"], c["n"],
                                     s["episodes"]])
                writer.writerow([name, task.name, "return IQM", "-", s["return"]["iqm"], s["return"]["iqm_low"],
                                 s["return"]["iqm_high"], s["return"]["n"], s["episodes"]])
    write_text(out / "summary.json", json.dumps({**meta, "summary": summary}, indent=1, allow_nan=True) + "\n")


def bar_plot(plt, summary: dict, names, tasks, path: Path) -> None:
    """``bars.png``: return, success rate and climb speed per task (columns) and policy (bars), with the
    intervals; ``plt`` is ``matplotlib.pyplot`` under a non-interactive backend."""
    rows = [("return", "return", 1), ("success", "success rate", 1), ("climb speed", "climb speed (cm/s)", 100)]
    fig, axes = plt.subplots(len(rows), len(tasks), figsize=(3.2 * len(tasks) + 0.5, 2.6 * len(rows)), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    x = np.arange(len(names))
    for j, task in enumerate(tasks):
        for i, (metric, label, scale) in enumerate(rows):
            ax = axes[i, j]
            cells = [summary[n][task.name][metric] for n in names]
            mean = np.array([c["mean"] for c in cells]) * scale
            err = np.array([[c["mean"] - c["low"], c["high"] - c["mean"]] for c in cells]).T * scale
            ax.bar(x, mean, yerr=err, capsize=3, color=[colors[k % len(colors)] for k in range(len(names))])
            ax.axhline(0.0, color="k", lw=0.5)
            ax.set_xticks(x, names, fontsize=6, rotation=30, ha="right")
            if i == 0:
                ax.set_title(task.name)
            if j == 0:
                ax.set_ylabel(label)
    fig.suptitle("Mean per policy and task, with 95 % bootstrap intervals", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)
