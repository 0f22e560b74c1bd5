"""Issue 24's targets for the generalist, each as measured from a table's record and met or not."""

from __future__ import annotations

import numpy as np

from snake_gym.comparison.names import FAMILY_NAME, PER_TASK_NAME, generalist_of
from snake_gym.comparison.tables import fmt


def targets(record: dict) -> list[str]:
    """The targets as a Markdown table; ``record["targets"]`` becomes ``{target: met}``.  ``record`` is a
    generalist table's (``columns``, ``groups``, ``per_context``, ``summary``, ``training_runs``, and the peak
    force felt on PoleHeld where that was evaluated)."""
    pc, summary = record["per_context"], record["summary"]
    g, fam, per = generalist_of(record), FAMILY_NAME, PER_TASK_NAME
    named = [n for n in record["columns"] if record["groups"][n] == "named"]
    out = ["## The targets of issue 24, as measured", "", "| target | measured | met |", "|---|---|---|"]
    results = {}

    def row(text, measured, ok):
        results[text] = bool(ok)
        out.append(f"| {text} | {measured} | {'yes' if ok else '**no**'} |")

    overlap = [n for n in named if pc[g][n][2] >= pc[fam][n][1]]
    row("success at least the best single fixed rho's on every named context (intervals overlapping or above)",
        "; ".join(f"{n} {pc[g][n][0]:.2f} vs {pc[fam][n][0]:.2f}" for n in named), len(overlap) == len(named))
    p = summary[g]["improvement"][f"{fam}, named"]
    row("P(improvement) over the best single fixed rho on the named contexts >= 0.7, interval's lower end > 0.5",
        fmt(p), p[0] >= 0.7 and p[1] > 0.5)
    inside = [n for n in named if pc[g][n][0] >= pc[per][n][1]]
    need = min(4, len(named))
    row(f"within (or above) the per-task fixed rho's interval on >= {need} of {len(named)} named contexts",
        f"{len(inside)} of {len(named)} ({', '.join(inside) or 'none'})", len(inside) >= need)
    test = {s: (summary[g][s]["mean"], summary[fam][s]["mean"]) for s in ("test_interpolation", "test_extrapolation")
            if s in summary[g]}
    if test:
        row("on the held-out test splits, success at least the best single fixed rho's (intervals overlapping "
            "or above)", "; ".join(f"{s}: {fmt(a)} vs {fmt(b)}" for s, (a, b) in test.items()),
            all(a[2] >= b[1] for a, b in test.values()))
    if test and "train" in summary[g]:
        train = summary[g]["train"]["mean"][0]
        out.append(f"| (reported) the gap from the training distribution to the test splits | train {train:.2f}; "
                   + "; ".join(f"{s} {a[0]:.2f} ({a[0] - train:+.2f})" for s, (a, _) in test.items()) + " | |")
    normal, double = summary[g]["named"]["mean"][0], summary[g]["named x2"]["mean"][0]
    row("at twice the duration, success at most 5 points below its own at the normal duration",
        f"{double:.2f} against {normal:.2f} ({100 * (double - normal):+.0f} points)", double >= normal - 0.05)
    force = record.get("peak_hold_force_n_poleheld", {})
    if g in force and per in force:
        gf, pf = float(np.mean(force[g])), float(np.mean(force[per]))
        gs, ps = pc[g]["PoleHeld"][0], pc[per]["PoleHeld"][0]
        row("on PoleHeld, peak force felt <= 0.7x the most successful fixed rho's at equal or better success",
            f"{gf:.1f} N against {pf:.1f} N ({gf / pf:.2f}x), success {gs:.2f} against {ps:.2f}",
            gf <= 0.7 * pf and gs >= ps - 1e-12)
    wall = [b["wall_s"] for b in record["training_runs"] if b.get("wall_s")]
    row("training budget per run within 1 hour on 2 cores",
        f"{record['training_runs'][0]['steps']} steps, {min(wall):.0f}-{max(wall):.0f} s a run" if wall else "n/a",
        bool(wall) and max(wall) <= 3600)
    record["targets"] = results
    return out
