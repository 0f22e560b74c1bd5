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

Every target has its row: one that the table could not measure (a context, split or row it left out) is
"not measured" and not met.  The force is a comparison of the means over runs (no interval).  The paired
tables above the targets give each context the protocol's own test (non-inferiority from a baseline's 90 %),
so a context of the superiority targets may be "met" there (non-inferior) and not here.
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
#: A target's measure where the table lacks what it reads.
NOT_MEASURED = "not measured (the table has no such column or row)"


def _cell(row: dict) -> str:
    return (f"{100 * row['policy_success']:.0f} % vs {100 * row['baseline_success']:.0f} %, lower bound "
            f"{100 * row['low']:+.1f} points")


def learner_targets(record: dict) -> list[str]:
    """The targets as a Markdown section; ``record["targets"]`` becomes ``{target: met}``.  ``record``: a table's
    (``columns``, ``groups``, ``paired``, ``summary``, ``training_runs``, the peak force on PoleHeld where it was
    evaluated, and ``campaign`` with the campaign's compute where the command line gave it).

    Raises:
        KeyError: the record lacks the learners' pair with the single fixed rho (every other missing piece is
            a target not measured).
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
        text = f"superior (lower bound > 0) to the single fixed rho on {n}"
        if n in fam:
            row(text, _cell(fam[n]), fam[n]["low"] > 0)
        else:
            row(text, NOT_MEASURED, False)
    force = record.get("peak_hold_force_n_poleheld", {})
    text = f"on PoleHeld, peak force felt <= {PEAK_FORCE_RATIO}x the single fixed rho's, success non-inferior"
    if g in force and FAMILY_NAME in force and "PoleHeld" in fam:
        gf, ff = float(np.mean(force[g])), float(np.mean(force[FAMILY_NAME]))
        held = fam["PoleHeld"]
        ratio = f"{gf / ff:.2f}x" if ff > 0 else "the fixed rho felt none"
        row(text, f"{gf:.1f} N against {ff:.1f} N ({ratio}); {_cell(held)}",
            gf <= PEAK_FORCE_RATIO * ff and held["low"] > -NON_INFERIORITY_MARGIN)
    else:
        row(text, NOT_MEASURED, False)
    iv_a = paired.get(f"{g} vs {IV_A}", {})
    for split in HELD_OUT_SPLITS:
        text = f"on {split}, success at least the single fixed rho's and IV-A's (non-inferior to both)"
        against = [(b, rows[split]) for b, rows in ((FAMILY_NAME, fam), (IV_A, iv_a)) if split in rows]
        row(text, "; ".join(f"{b}: {_cell(r)}" for b, r in against) + ("" if len(against) == 2 else
                                                                         f" ({NOT_MEASURED} against both)"),
            len(against) == 2 and all(r["low"] > -NON_INFERIORITY_MARGIN for _, r in against))
    p = record["summary"].get(g, {}).get("improvement", {}).get(f"{SCHEDULED_NAME}, named")
    text = ("ahead of the scheduled rho on the aggregate: P(improvement) on the named contexts > 0.5, its interval's "
            "lower end too")
    if p is not None:
        means = {name: record["summary"][name]["named"]["mean"][0] for name in (g, SCHEDULED_NAME)}
        row(text, f"P = {fmt(p)}; mean success {means[g]:.2f} against {means[SCHEDULED_NAME]:.2f}",
            p[0] > 0.5 and p[1] > 0.5)
    else:
        row(text, NOT_MEASURED, False)
    wall = [r["wall_s"] for r in record["training_runs"] if r.get("wall_s")]
    campaign = record.get("campaign") or {}
    compute = (f"{record['training_runs'][0].get('steps')} steps a run, {min(wall) / 60:.0f}-{max(wall) / 60:.0f} "
               "min of training each" if wall else "n/a")
    if campaign.get("compute_s"):
        compute += (f"; the campaign so far: {campaign['compute_s'] / 3600:.1f} h over {campaign['trials']} trials "
                    f"(its status page's count), on {campaign.get('machine') or 'the machines its trials name'}")
    out.append(f"| (reported) the compute per run and for the whole campaign | {compute} | |")
    record["targets"] = results
    return out
