"""The evaluation's tables and plots, shared by ``scripts/evaluate.py`` and the sweeps of
:mod:`snake_gym.sweep`: a Markdown table per task, ``episodes.csv``, ``summary.csv`` and ``summary.json``, and
the bar chart of return, success and climb speed, all from :func:`snake_gym.evaluation.summarize` cells
(``summary[policy][task]``) and written whole or not at all (:mod:`snake_gym.atomic_files`); and the main
job's other plots: the fixed-offset fronts with their Pareto points (:func:`front_plot`), the traces like the
paper's Fig. 5 and 6 (:func:`trace_plots`), the learning curves (:func:`learning_curve_plot`) and the videos
(:func:`videos`).
"""

from __future__ import annotations

import csv
import json
import math
import textwrap
from pathlib import Path

import numpy as np

from snake_gym.atomic_files import open_replacing, save_figure, write_text
from snake_gym.evaluation import METRICS, evaluation_seeds

#: The task whose tables add the hand's columns.
HELD = "PoleHeld-v2"
#: Columns of the printed table: (metric, header, scale, digits); the held task adds HELD_COLUMNS.
#: Success first (the objective), return after it.
COLUMNS = [("success", "success %", 100, 0), ("return", "return", 1, 1), ("fell", "fell %", 100, 0),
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
        cols = COLUMNS + (HELD_COLUMNS if task.name.startswith(HELD) else [])
        lines.append(f"\n### {task.name}\n")
        lines.append("| policy | " + " | ".join(h for _, h, _, _ in cols[:2]) + " | return IQM | "
                     + " | ".join(h for _, h, _, _ in cols[2:]) + " |")
        lines.append("|---" * (len(cols) + 2) + "|")
        for name in names:
            s = summary[name][task.name]
            cells = [fmt(s[m], sc, d) for m, _, sc, d in cols]
            r = s["return"]
            iqm = f"{r['iqm']:.1f}"
            lines.append(f"| {name} | {cells[0]} | {cells[1]} | {iqm} | " + " | ".join(cells[2:]) + " |")
    return "\n".join(lines) + "\n"


def wilson_cell(cell: dict) -> dict:
    """A success cell with its Wilson interval as ``low`` and ``high`` (a cell summarised before the Wilson
    interval was recorded keeps its bootstrap one)."""
    if "wilson_low" not in cell:
        return cell
    return {**cell, "low": cell["wilson_low"], "high": cell["wilson_high"]}


def success_table(summary: dict, names, tasks) -> str:
    """One Markdown table of the success rate (%, with its 95 % Wilson score interval): a row per policy of
    ``names``, a column per task, from :func:`~snake_gym.evaluation.summarize` cells ``summary[policy][task]``
    (``tasks``: names).  The headline of an evaluation, as the README shows it."""
    lines = ["| policy | " + " | ".join(tasks) + " |", "|---" * (len(tasks) + 1) + "|"]
    for name in names:
        lines.append(f"| {name} | " + " | ".join(fmt(wilson_cell(summary[name][t]["success"]), 100, 0)
                                                 for t in tasks) + " |")
    return "\n".join(lines) + "\n"


def write_files(out: Path, results, summary: dict, names, tasks, meta: dict, extra: dict | None = None,
                paired: dict | None = None) -> None:
    """``episodes.csv`` (a row per :class:`~snake_gym.evaluation.EpisodeResult` of ``results``, with the
    columns of ``extra``, ``{column: values parallel to results}``, at the end), ``summary.csv`` (a row per
    policy, task and metric) and ``summary.json`` (``meta``, the summary, and the ``paired`` comparisons of
    :func:`snake_gym.comparison.paired.paired_comparisons` where given) in ``out``, each written whole or not
    at all."""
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
    record = {**meta, "summary": summary, **({"paired": paired} if paired else {})}
    write_text(out / "summary.json", json.dumps(record, indent=1, allow_nan=True) + "\n")


#: The longest name a bar is labelled with (the main job's are 27 characters at most); a plot with a longer one
#: (a sweep's policy: its algorithm and overrides, a curriculum's callback or a tuning's five settings) numbers
#: its bars and keys the numbers below the panels.
TICK_WIDTH = 32


def bar_plot(plt, summary: dict, names, tasks, path: Path) -> None:
    """``bars.png``: return, success rate and climb speed per task (columns) and policy (bars), with the
    intervals; ``plt`` is ``matplotlib.pyplot`` under a non-interactive backend."""
    rows = [("return", "return", 1), ("success", "success rate", 1), ("climb speed", "climb speed (cm/s)", 100)]
    width = 3.2 * len(tasks) + 0.5
    keyed = any(len(str(n)) > TICK_WIDTH for n in names)
    key = [textwrap.fill(f"{k + 1}: {n}", int(width * 18), subsequent_indent="    ")
           for k, n in enumerate(names)] if keyed else []
    key_in = 0.12 * sum(line.count("\n") + 1 for line in key) + (0.2 if keyed else 0.0)
    fig, axes = plt.subplots(len(rows), len(tasks), figsize=(width, 2.6 * len(rows) + key_in), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    x = np.arange(len(names))
    ticks = [str(k + 1) for k in range(len(names))] if keyed else list(names)
    for j, task in enumerate(tasks):
        for i, (metric, label, scale) in enumerate(rows):
            ax = axes[i, j]
            cells = [summary[n][task.name][metric] for n in names]
            mean = np.array([c["mean"] for c in cells]) * scale
            err = np.array([[c["mean"] - c["low"], c["high"] - c["mean"]] for c in cells]).T * scale
            ax.bar(x, mean, yerr=err, capsize=3, color=[colors[k % len(colors)] for k in range(len(names))])
            ax.axhline(0.0, color="k", lw=0.5)
            if keyed:
                ax.set_xticks(x, ticks, fontsize=7)
            else:
                ax.set_xticks(x, ticks, fontsize=6, rotation=30, ha="right")
            if i == 0:
                ax.set_title(task.name)
            if j == 0:
                ax.set_ylabel(label)
    fig.suptitle("Mean per policy and task, with 95 % bootstrap intervals", fontsize=10)
    bottom = key_in / fig.get_figheight()
    if keyed:
        fig.text(0.02, bottom - 0.1 / fig.get_figheight(), "\n".join(key), fontsize=6, va="top", ha="left",
                 family="monospace")
    fig.tight_layout(rect=(0.0, bottom, 1.0, 1.0))
    save_figure(fig, path, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------- plots of scripts/evaluate.py
#: The fronts drawn: task -> (cost metric, its record field, axis label, log axis, a limit line or None).
FRONTS = {
    HELD: ("peak hold force", "peak_hold_force_n", "peak force the hand felt (N)", True,
           (140.0, "140 N (ISO/TS 15066, hand)")),
    "PoleClimb-v2": ("energy per metre", "motor_energy_per_metre", "motor energy per metre climbed (N² m s)", True,
                     None),
}


def pareto(points):
    """Indices of the points ``(speed, cost)`` no other point beats in both (higher speed, lower cost), by cost."""
    keep = []
    for i, (v, f) in enumerate(points):
        if not any((v2 >= v and f2 <= f) and (v2 > v or f2 < f) for v2, f2 in points):
            keep.append(i)
    return sorted(keep, key=lambda i: points[i][1])


def front_plot(plt, task: str, grid_results, summary: dict, names, path: Path) -> None:
    """The plot at ``path`` of climb speed (cm/s) against ``task``'s cost (:data:`FRONTS`): the fixed-offset grid
    points of ``grid_results`` (their episodes' means; a point with any fall is left out and counted in the
    title), their Pareto front (:func:`pareto`), and each policy of ``names`` from its ``summary`` cell with its
    intervals; ``plt`` is ``matplotlib.pyplot`` under a non-interactive backend."""
    metric, field_name, xlabel, log, limit = FRONTS[task]
    cells, fell = {}, 0
    for r in grid_results:
        if r.task == task:
            cells.setdefault(r.policy, []).append(r.record)
    for name in [n for n, recs in cells.items() if any(x.fell for x in recs)]:  # off the scale: counted instead
        del cells[name]
        fell += 1
    points = [(np.mean([x.climb_speed_m_s for x in recs]) * 100, np.nanmean([getattr(x, field_name) for x in recs]))
              for recs in cells.values()]
    refs = [name.split(":")[0] for name in cells]
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for ref, marker in (("estimate", "o"), ("command", "s")):
        sel = [p for p, r in zip(points, refs) if r == ref]
        if sel:
            ax.scatter(*zip(*[(f, v) for v, f in sel]), s=14, marker=marker, color="0.6",
                       label=f"fixed offsets, phase_reference={ref}")
    front = pareto(points)
    ax.plot([points[i][1] for i in front], [points[i][0] for i in front], color="0.3", lw=1,
            label="front of the fixed-offset grid")
    for name in names:
        s = summary[name][task]
        f, v = s[metric], s["climb speed"]
        if f["n"] == 0:
            continue
        ax.errorbar(f["mean"], v["mean"] * 100, xerr=[[f["mean"] - f["low"]], [f["high"] - f["mean"]]],
                    yerr=[[(v["mean"] - v["low"]) * 100], [(v["high"] - v["mean"]) * 100]], fmt="D", ms=6,
                    capsize=3, label=name)
    if limit is not None:
        ax.axvline(limit[0], color="tab:red", lw=0.8, ls="--", label=limit[1])
    if log:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("climb speed over the episode (cm/s)")
    ax.set_title(f"{task}: climb against {metric}" + (f" ({fell} grid points that fell not drawn)" if fell else ""),
                 fontsize=9)
    ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def trace_plots(plt, results, names, out: Path) -> list[str]:
    """``traces_transition.png``, ``traces_widening.png`` and ``traces_held.png`` in ``out``, from the traces of
    ``results`` (a line per policy of ``names``): estimated and commanded amplitude or phase (rad), height (m)
    and the hand's force (N) against time (s), as the paper's Fig. 5 and 6; a plot whose task has no trace is
    skipped.  Returns the names of the files written."""
    traces = {(r.policy, r.task): r.record.trace for r in results if r.record.trace is not None}
    specs = {
        "transition": ("PoleTransition-v2", [("A (rad)", lambda t: t["alpha_est"][:, 1], lambda t: t["alpha_cmd"][:, 1]),
                                             ("height (m)", lambda t: t["com_height"], None)],
                       "10 -> 5 cm narrowing: estimated (solid) and commanded (dotted) amplitude (cf. paper Fig. 5)"),
        "widening": ("PoleWidening-v2", [("A (rad)", lambda t: t["alpha_est"][:, 1], lambda t: t["alpha_cmd"][:, 1]),
                                         ("height (m)", lambda t: t["com_height"], None)],
                     "5 -> 10 cm widening: estimated (solid) and commanded (dotted) amplitude"),
        "held": (HELD, [("phi (rad)", lambda t: t["alpha_est"][:, 0], lambda t: t["alpha_cmd"][:, 0]),
                        ("height (m)", lambda t: t["com_height"], None),
                        ("force from hand (N)", lambda t: t["holding_force"], None)],
                 "Held by a person's hand (grey): phase estimated (solid) and commanded (dotted) (cf. paper Fig. 6)"),
    }
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    written = []
    for key, (task, rows, title) in specs.items():
        if not any(k[1] == task for k in traces):
            continue
        fig, axes = plt.subplots(len(rows), 1, figsize=(7, 2.0 * len(rows) + 0.6), sharex=True)
        for k, name in enumerate(names):
            t = traces.get((name, task))
            if t is None:
                continue
            c = colors[k % len(colors)]
            for ax, (label, solid, dotted) in zip(axes, rows):
                ax.plot(t["time"], solid(t), color=c, lw=1, label=name)
                if dotted is not None:
                    ax.plot(t["time"], dotted(t), color=c, lw=0.8, ls=":")
                ax.set_ylabel(label)
                if key == "held" and t["held"].any():
                    held_t = t["time"][t["held"]]
                    ax.axvspan(held_t[0], held_t[-1], color="0.9", zorder=0)
        axes[0].legend(fontsize=6)
        axes[-1].set_xlabel("time (s)")
        axes[0].set_title(title, fontsize=9)
        fig.tight_layout()
        save_figure(fig, out / f"traces_{key}.png", dpi=100)
        plt.close(fig)
        written.append(f"traces_{key}.png")
    return written


def learning_curve_plot(plt, models_dir: Path, path: Path, only=None) -> bool:
    """The learning curves of the learned policies under ``models_dir`` (those named in ``only``, if given) in
    one plot; False if none has one."""
    from snake_gym.learned import find_learned_policies, learning_curve

    curves = {}
    for name, factory in find_learned_policies(models_dir).items():
        if only is not None and name not in only:
            continue
        curve = learning_curve(Path(factory.args[0]))
        if curve is not None:
            curves[name] = curve
    if not curves:
        return False
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, (steps, ret) in curves.items():
        ax.plot(steps, ret, label=name)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean evaluation return")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)
    return True


def video_module():
    """``imageio.v2``, with the mp4 writer (``pip install -e '.[video]'``).

    Raises:
        SystemExit: imageio or imageio-ffmpeg is not installed.
    """
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401  (the mp4 writer)
    except ImportError:
        raise SystemExit("--video needs imageio and imageio-ffmpeg: pip install -e '.[video]'") from None
    return imageio


def videos(entries: dict, tasks, seed: int, out: Path) -> list[Path]:
    """An mp4 of one episode (seed ``seed``) per policy entry and task, ``out/videos/<policy>__<task>.mp4``, a
    frame per step; the paths written."""
    from snake_gym.atomic_files import replacing
    from snake_gym.evaluation import make_env, resolve_policy, run_episode

    imageio = video_module()
    written = []
    (out / "videos").mkdir(exist_ok=True)
    for name, entry in entries.items():
        for task in tasks:
            policy = resolve_policy(entry, task)
            env = make_env(task, policy, render_mode="rgb_array")
            path = out / "videos" / f"{name.replace(' ', '_').replace(':', '')}__{task.name}.mp4"
            with (replacing(path) as tmp,
                  imageio.get_writer(tmp, fps=env.metadata["render_fps"], macro_block_size=8) as writer):
                run_episode(env, policy, seed, on_step=lambda *_: writer.append_data(env.render()))
            env.close()
            written.append(path)
    return written
