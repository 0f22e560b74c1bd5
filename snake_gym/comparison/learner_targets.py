"""Issue 38's targets for the learners' final runs, each as measured from a table's record and met or not.

The record is a table over runs of the campaign's final runs (:func:`snake_gym.comparison.generalist.make_record`
with ``targets_of="learners"``): its named contexts are the round poles and the pipes, its groups the variants
and the family's splits, its rows the runs (:func:`~snake_gym.comparison.names.generalist_of`), the fixed
baselines, the scheduled rho and IV-A on every column.  Every target reads the paired comparisons over runs
(:func:`snake_gym.comparison.paired.paired_over_runs`: the lower bound is the lower of the stratified
bootstrap's and Newcombe's over the common seeds), so each claim is one the evaluation seeds support:

* **non-inferiority** to the single fixed rho on every named context where that rho succeeds at least
  :data:`~snake_gym.comparison.verdicts.STRONG_BASELINE` (95 %): the lower bound above minus
  :data:`~snake_gym.comparison.verdicts.NON_INFERIORITY_MARGIN` (5 points);
* **superiority** to it on :data:`SUPERIORITY_CONTEXTS` (the widening step, the widening taper and the pipe's
  transition): the lower bound above 0;
* on PoleHeld, the **peak force** the hand felt at most :data:`PEAK_FORCE_RATIO` times the single fixed rho's
  (means over runs), with success non-inferior;
* on each **held-out split** (interpolation, extrapolation, the pipe's), success at least the single fixed rho's
  and IV-A's: non-inferior to both (the protocol's sense of "at least");
* **ahead of the scheduled rho on the aggregate**: the probability of improvement over it on the named
  contexts above 0.5, its interval's lower end too;
* the **compute** per run and for the campaign, stated (not a test).
"""

from __future__ import annotations

import numpy as np

from baselines import SCHEDULED_NAME
from snake_gym.comparison.names import FAMILY_NAME, generalist_of
from snake_gym.comparison.tables import fmt
from snake_gym.comparison.verdicts import NON_INFERIORITY_MARGIN, STRONG_BASELINE

#: Where the learners must beat the single fixed rho: the contexts it fails most (issue 38).
SUPERIORITY_CONTEXTS = ("PoleWidening", "PoleWideningTaper", "PipeTransition")
#: The held-out splits the learners must hold against the single fixed rho and IV-A.
HELD_OUT_SPLITS = ("test_interpolation", "test_extrapolation", "test_pipe")
#: The most peak force on PoleHeld the learners may use, as a share of the single fixed rho's.
PEAK_FORCE_RATIO = 0.7
IV_A = "IV-A curvature compliance"


def _cell(row: dict) -> str:
    return (f"{100 * row['policy_success']:.0f} % vs {100 * row['baseline_success']:.0f} %, lower bound "
            f"{100 * row['low']:+.1f} points")


def learner_targets(record: dict) -> list[str]:
    """The targets as a Markdown section; ``record["targets"]`` becomes ``{target: met}``.  ``record``: a table's
    (``columns``, ``groups``, ``paired``, ``summary``, ``training_runs``, the peak force on PoleHeld where it was
    evaluated, and ``campaign`` with the campaign's compute where the command line gave it).

    Raises:
        KeyError: the record lacks the pairs the targets read (the learners against the single fixed rho,
            against IV-A on the splits, and the scheduled rho's row).
    """
    g = generalist_of(record)
    paired, groups = record["paired"], record["groups"]
    fam = paired[f"{g} vs {FAMILY_NAME}"]
    named = [n for n in record["columns"] if groups[n] == "named"]
    out = ["## The targets of issue 38, as measured", "",
           "Evaluation seeds only; each lower bound is that of the 95 % paired interval over runs "
           "(`paired_over_runs`).", "", "| target | measured | met |", "|---|---|---|"]
    results = {}

    def row(text, measured, ok):
        results[text] = bool(ok)
        out.append(f"| {text} | {measured} | {'yes' if ok else '**no**'} |")

    strong = [n for n in named if fam[n]["baseline_success"] >= STRONG_BASELINE]
    row(f"non-inferior (lower bound > -{100 * NON_INFERIORITY_MARGIN:.0f} points) to the single fixed rho wherever "
        f"it succeeds >= {100 * STRONG_BASELINE:.0f} % (round poles and pipes)",
        "; ".join(f"{n}: {_cell(fam[n])}" for n in strong) or "no such context",
        bool(strong) and all(fam[n]["low"] > -NON_INFERIORITY_MARGIN for n in strong))
    for n in SUPERIORITY_CONTEXTS:
        if n in fam:
            row(f"superior (lower bound > 0) to the single fixed rho on {n}", _cell(fam[n]), fam[n]["low"] > 0)
    force = record.get("peak_hold_force_n_poleheld", {})
    if g in force and FAMILY_NAME in force and "PoleHeld" in fam:
        gf, ff = float(np.mean(force[g])), float(np.mean(force[FAMILY_NAME]))
        held = fam["PoleHeld"]
        row(f"on PoleHeld, peak force felt <= {PEAK_FORCE_RATIO}x the single fixed rho's, success non-inferior",
            f"{gf:.1f} N against {ff:.1f} N ({gf / ff:.2f}x); {_cell(held)}",
            gf <= PEAK_FORCE_RATIO * ff and held["low"] > -NON_INFERIORITY_MARGIN)
    iv_a = paired.get(f"{g} vs {IV_A}", {})
    for split in HELD_OUT_SPLITS:
        if split not in fam:
            continue
        against = [(FAMILY_NAME, fam[split])] + ([(IV_A, iv_a[split])] if split in iv_a else [])
        row(f"on {split}, success at least the single fixed rho's and IV-A's (non-inferior to both)",
            "; ".join(f"{b}: {_cell(r)}" for b, r in against),
            len(against) == 2 and all(r["low"] > -NON_INFERIORITY_MARGIN for _, r in against))
    p = record["summary"][g]["improvement"].get(f"{SCHEDULED_NAME}, named")
    if p is not None:
        means = {name: record["summary"][name]["named"]["mean"][0] for name in (g, SCHEDULED_NAME)}
        row("ahead of the scheduled rho on the aggregate: P(improvement) on the named contexts > 0.5, its "
            "interval's lower end too",
            f"P = {fmt(p)}; mean success {means[g]:.2f} against {means[SCHEDULED_NAME]:.2f}", p[0] > 0.5 and p[1] > 0.5)
    wall = [r["wall_s"] for r in record["training_runs"] if r.get("wall_s")]
    campaign = record.get("campaign") or {}
    compute = (f"{record['training_runs'][0].get('steps')} steps a run, {min(wall) / 60:.0f}-{max(wall) / 60:.0f} "
               "min of training each" if wall else "n/a")
    if campaign.get("compute_s"):
        compute += (f"; the campaign: {campaign['compute_s'] / 3600:.1f} h over {campaign['trials']} trials, "
                    f"on {campaign.get('machine') or 'the machines its trials name'}")
    out.append(f"| (reported) the compute per run and for the whole campaign | {compute} | |")
    record["targets"] = results
    return out
