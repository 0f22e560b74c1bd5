"""The comparison's targets as tests (snake_gym.comparison.verdicts): which test each context asks, and where
the verdict flips."""

import math
from types import SimpleNamespace

import pytest

from snake_gym.comparison import verdicts as v


def test_the_constants():
    assert (v.NON_INFERIORITY_MARGIN, v.STRONG_BASELINE, v.WEAK_BASELINE) == (0.05, 0.95, 0.90)


@pytest.mark.parametrize("success, test", [
    (1.0, "non-inferiority"),
    (0.95, "non-inferiority"),
    (0.9499999, "non-inferiority"),  # the grey zone: the weaker claim
    (0.9, "non-inferiority"),
    (0.8999999, "superiority"),
    (0.0, "superiority"),
])
def test_which_test_flips_at_the_baselines(success, test):
    assert v.which_test(success) == test
    assert v.verdict(success, 0.0).test == test


def test_non_inferiority_is_met_strictly_above_minus_the_margin():
    at = v.verdict(0.97, -0.05)
    assert at.test == "non-inferiority" and at.threshold == -0.05 and not at.met
    assert at.text == "not shown non-inferior (lower bound -0.050 <= -0.05)"
    above = v.verdict(0.97, -0.0499)
    assert above.met and above.lower_bound == -0.0499
    assert above.text == "non-inferior (lower bound -0.0499 > -0.05)"  # not shown as -0.050
    assert v.verdict(0.97, -0.031).text == "non-inferior (lower bound -0.031 > -0.05)"
    assert v.verdict(0.92, -0.0499).met and not v.verdict(0.92, -0.0501).met  # the grey zone alike
    assert v.verdict(0.97, -0.08, margin=0.1).met and v.verdict(0.97, -0.08, margin=0.1).threshold == -0.1


def test_superiority_is_met_strictly_above_zero():
    at = v.verdict(0.5, 0.0)
    assert at.test == "superiority" and at.threshold == 0.0 and not at.met
    assert at.text == "not shown superior (lower bound 0.000 <= 0)"
    above = v.verdict(0.5, 1e-9)
    assert above.met and above.text == "superior (lower bound 0.000000001 > 0)"
    assert v.verdict(0.5, 0.12).text == "superior (lower bound 0.120 > 0)"
    assert v.verdict(0.5, -0.012).text == "not shown superior (lower bound -0.012 <= 0)"
    assert not v.verdict(0.8999999, -0.01).met  # superiority asked, though non-inferiority would be met


def test_verdicts_and_their_table_have_one_row_per_context():
    per_context = {"PoleThin": (0.97, -0.031), "PoleThick": (0.9499999, -0.07), "PoleTilted": (0.6, 0.1),
                   "PoleWet": (0.85, -0.2)}
    out = v.verdicts(per_context)
    assert list(out) == list(per_context)
    assert [(o.test, o.met) for o in out.values()] == [("non-inferiority", True), ("non-inferiority", False),
                                                       ("superiority", True), ("superiority", False)]
    table = v.verdict_table(out)
    assert table[0] == "| context | baseline success | test | paired difference's lower bound | verdict |"
    assert len(table) == 2 + len(per_context)
    for line, (name, verdict) in zip(table[2:], out.items()):
        assert line.startswith(f"| {name} | ") and line.endswith(f" | {verdict.text} |")
        assert line.count("|") == 6
    # A success just below 0.95 is not shown as 0.950 beside a test that 0.95 would not ask for.
    assert table[3].startswith("| PoleThick | 0.9499999 | non-inferiority | -0.070 | not shown non-inferior")
    assert v.verdict_table({}) == table[:2]


@pytest.mark.parametrize("success, low", [
    (1.01, 0.0), (-0.01, 0.0), (math.nan, 0.0),
    (0.9, 1.01), (0.9, -1.01), (0.9, math.nan),
])
def test_bad_inputs_raise(success, low):
    with pytest.raises(ValueError):
        v.verdict(success, low)
    with pytest.raises(ValueError, match="PoleThin"):
        v.verdicts({"PoleThin": (success, low)})


def test_bad_margins_and_pairs_raise():
    for margin in (-0.01, 1.0, math.nan):
        with pytest.raises(ValueError, match="margin"):
            v.verdict(0.97, 0.0, margin=margin)
    with pytest.raises(ValueError, match="success"):
        v.which_test(1.5)
    with pytest.raises(ValueError, match="PoleThin"):
        v.verdicts({"PoleThin": (0.9, 0.0, 1.0)})


# ------------------------------------------------------------------ an evaluation's paired comparisons
def _results(outcomes: dict):
    """EpisodeResult-like records: ``{(policy, task): [success per seed]}`` over seeds 0, 1, ..."""
    from types import SimpleNamespace

    return [SimpleNamespace(policy=p, task=t, record=SimpleNamespace(seed=seed, success=bool(s)))
            for (p, t), successes in outcomes.items() for seed, s in enumerate(successes)]


def test_a_paired_row_compares_seed_by_seed_and_asks_the_test_the_baseline_calls_for():
    from snake_gym.comparison.paired import paired_row
    from snake_gym.stats import mcnemar_exact, paired_difference_interval

    learner, base = [1, 1, 0, 1, 1, 1, 1, 1, 0, 1], [1, 0, 0, 1, 0, 0, 1, 0, 0, 1]
    results = _results({("L", "T"): learner, ("B", "T"): base, ("B", "U"): [1] * 10, ("L", "U"): [1] * 10})
    row = paired_row(results, "L", "B", "T")
    d, low, high = paired_difference_interval(learner, base)
    assert (row["difference"], row["low"], row["high"]) == (d, low, high) and row["seeds"] == 10
    assert (row["mcnemar_b"], row["mcnemar_c"], row["mcnemar_p"]) == tuple(mcnemar_exact(learner, base))
    assert row["baseline_success"] == 0.4 and row["test"] == "superiority" and row["met"] == (low > 0)
    tied = paired_row(results, "L", "B", "U")  # both always succeed: only non-inferiority can be asked
    assert tied["test"] == "non-inferiority" and tied["difference"] == 0.0
    assert not tied["met"]  # 10 seeds cannot show a lower bound above -5 points
    with pytest.raises(ValueError, match="no seed in common"):
        paired_row(results, "L", "B", "nowhere")


def test_the_paired_comparisons_leave_out_a_pair_whose_policy_is_missing_and_tabulate_each_task():
    from snake_gym.comparison.paired import paired_comparisons, paired_section

    results = _results({("L", "T"): [1, 1], ("B", "T"): [1, 0]})
    out = paired_comparisons(results, ["L", "B"], ["T"], pairs=(("L", "B"), ("L", "missing")))
    assert list(out) == ["L vs B"] and list(out["L vs B"]) == ["T"]
    text = paired_section(out)
    assert "### L vs B" in text and text.count("\n| T |") == 1 and "(1 vs 0)" in text
    assert paired_section({}) == ""


# ------------------------------------------------------------------------------------------------ over runs
def _column(name, seeds):
    return SimpleNamespace(name=name, context=name, seeds=list(seeds))


def _episodes(by_policy):
    """``{(policy, column): [records]}`` from ``{(policy, column): {seed: success}}``, the seeds shuffled."""
    return {key: [SimpleNamespace(seed=seed, success=bool(s)) for seed, s in sorted(v.items(), reverse=True)]
            for key, v in by_policy.items()}


def test_run_outcomes_order_each_run_by_the_columns_seeds_and_leave_out_a_column_without_entry():
    from snake_gym.comparison.scores import run_outcomes

    cols = [_column("T", [7, 8, 9]), _column("U", [7, 8, 9])]
    episodes = _episodes({("a", "T"): {7: 1, 8: 0, 9: 1}, ("b", "T"): {7: 0, 8: 0, 9: 1}, ("a", "U"): {7: 1, 8: 1, 9: 1}})
    rows = {"two runs": [lambda c, ctx: "a", lambda c, ctx: "b"], "one": [lambda c, ctx: "a"]}
    out = run_outcomes(cols, episodes, rows)
    assert out["two runs"] == {"T": {"seeds": [7, 8, 9], "runs": [[1.0, 0.0, 1.0], [0.0, 0.0, 1.0]]}}  # no b on U
    assert out["one"] == {"T": {"seeds": [7, 8, 9], "runs": [[1.0, 0.0, 1.0]]},
                          "U": {"seeds": [7, 8, 9], "runs": [[1.0, 1.0, 1.0]]}}
    episodes[("b", "T")].pop()  # one run on other seeds than the other's
    with pytest.raises(ValueError, match="the same in every run"):
        run_outcomes(cols, episodes, rows)


def test_the_paired_verdict_over_runs_is_the_stratified_bootstrap_and_flips_with_the_policy():
    import numpy as np

    from snake_gym.comparison.paired import paired_over_runs, paired_runs_table
    from snake_gym.stats import rate_difference_interval, stratified_paired_interval

    rng = np.random.default_rng(0)
    base = (rng.random((5, 20)) < 0.5).astype(float)  # five runs of a baseline near 50 %
    seeds = list(range(20))
    outcomes = {"good": {"T": {"seeds": seeds, "runs": np.ones((1, 20)).tolist()}},
                "bad": {"T": {"seeds": seeds, "runs": np.zeros((1, 20)).tolist()}},
                "base": {"T": {"seeds": seeds, "runs": base.tolist()}}}
    good = paired_over_runs(outcomes, "good", "base", ["T"], rng=np.random.default_rng(3))["T"]
    d, low, high = stratified_paired_interval(np.ones((1, 1, 20)), base[:, None, :], rng=np.random.default_rng(3))
    _, seeds_low, seeds_high = rate_difference_interval(1.0, 20, float(base.mean()), 20)
    assert good["difference"] == d and good["bootstrap"] == [low, high]
    assert good["seeds_interval"] == [seeds_low, seeds_high]
    assert (good["low"], good["high"]) == (min(low, seeds_low), max(high, seeds_high))  # the wider of the two
    assert good["baseline_success"] == base.mean() and good["runs"] == [1, 5] and good["seeds"] == 20
    assert good["test"] == "superiority" and good["met"]
    bad = paired_over_runs(outcomes, "bad", "base", ["T"], rng=np.random.default_rng(3))["T"]
    assert bad["difference"] < 0 and not bad["met"]
    lines = paired_runs_table({"T": good})
    assert len(lines) == 3 and lines[2].startswith("| T | 1, 5 x 20 | 100 |") and "**met**" in lines[2]
    with pytest.raises(KeyError, match="no outcomes"):
        paired_over_runs(outcomes, "good", "base", ["U"], rng=rng)
    # only the seeds both played are paired: the first ten of the baseline's
    some = {"few": {"T": {"seeds": seeds[:10], "runs": np.ones((1, 10)).tolist()}}, "base": outcomes["base"]}
    row = paired_over_runs(some, "few", "base", ["T"], rng=np.random.default_rng(3))["T"]
    assert row["seeds"] == 10 and row["baseline_success"] == base[:, :10].mean()
    with pytest.raises(ValueError, match="share no seed"):
        paired_over_runs({"a": {"T": {"seeds": [1], "runs": [[1]]}}, "b": {"T": {"seeds": [2], "runs": [[1]]}}},
                         "a", "b", ["T"], rng=rng)


def test_the_verdict_over_runs_reads_newcombes_bound_over_the_seeds_where_the_bootstrap_collapses():
    import numpy as np

    from snake_gym.comparison.paired import paired_over_runs, paired_runs_table
    from snake_gym.stats import wilson

    def pair(a, b):
        """``a`` and ``b``: runs x seeds of successes on the same seeds."""
        seeds = list(range(np.shape(a)[1]))
        outcomes = {"a": {"T": {"seeds": seeds, "runs": np.asarray(a, float).tolist()}},
                    "b": {"T": {"seeds": seeds, "runs": np.asarray(b, float).tolist()}}}
        return paired_over_runs(outcomes, "a", "b", ["T"], rng=np.random.default_rng(0))["T"]

    # 10 of 10 against 9 of 10: no seed goes against the policy, so every resample is >= 0 and the bootstrap's
    # lower bound is 0; Newcombe's over the 10 seeds is -0.19, and non-inferiority is not shown
    row = pair(np.ones((1, 10)), [[1] * 9 + [0]])
    assert row["bootstrap"][0] == 0.0 and row["low"] == row["seeds_interval"][0] == pytest.approx(-0.1895, abs=1e-4)
    assert row["interval"] == "Newcombe over the seeds" and row["test"] == "non-inferiority" and not row["met"]
    assert "(Newcombe over the seeds)" in paired_runs_table({"T": row})[2]
    # ties in every episode: the bound is that of the seeds, however many runs share them
    tied = pair(np.ones((1, 10)), np.ones((5, 10)))
    assert tied["low"] == pytest.approx(-(1 - wilson(10, 10)[0])) and not tied["met"]
    assert pair(np.ones((5, 10)), np.ones((5, 10)))["low"] == tied["low"]  # five runs are one run's evidence
    assert not pair(np.ones((5, 50)), np.ones((5, 50)))["met"]  # 50 tied seeds: -0.071
    assert pair(np.ones((1, 100)), np.ones((1, 100)))["met"]  # 100: -0.037
    # a difference the seeds show clearly still shows: 100 % against 0 % on 10 seeds, +0.61
    clear = pair(np.ones((2, 10)), np.zeros((3, 10)))
    assert clear["test"] == "superiority" and clear["met"] and clear["low"] == pytest.approx(0.6075, abs=1e-4)


def test_the_improvement_table_adds_each_rows_ceiling_without_moving_its_intervals():
    import numpy as np

    from snake_gym import stats
    from snake_gym.comparison.tables import improvement_table

    success = {"ref": np.array([[1.0, 0.5], [0.9, 0.4]]), "tied": np.array([[1.0, 0.2], [1.0, 0.3]])}
    plain, with_ceiling = {}, {}
    a = improvement_table(success, "ref", ["g", "g"], ["g"], rng=np.random.default_rng(1), summary=plain)
    b = improvement_table(success, "ref", ["g", "g"], ["g"], rng=np.random.default_rng(1), summary=with_ceiling,
                          ceiling=True)
    assert plain["ref"]["improvement"] == with_ceiling["ref"]["improvement"]
    ceiling = stats.improvement_ceiling(success["tied"])
    assert ceiling == 0.75 and with_ceiling["ref"]["improvement_ceiling"] == {"tied, g": 0.75}
    assert b[2] == a[2][:-2] + " (ceiling 0.75) |" and "ceiling" not in "".join(a)


def _learners_record(rows: dict, force=None, improvement=(0.6, 0.55, 0.65)):
    """A table's record as issue 38's targets read it: ``rows`` ``{(baseline, column): (policy success,
    baseline success, lower bound)}``."""
    from snake_gym.comparison.names import FAMILY_NAME

    g = "learned: x_final"
    named = ["PoleClimb", "PoleHeld", "PoleWidening", "PipeTransition"]
    columns = named + ["test_interpolation", "test_extrapolation", "test_pipe"]
    paired = {}
    for (baseline, column), (ps, bs, low) in rows.items():
        paired.setdefault(f"{g} vs {baseline}", {})[column] = {"policy_success": ps, "baseline_success": bs,
                                                               "low": low}
    return {"generalist": g, "columns": columns, "groups": {c: "named" if c in named else c for c in columns},
            "paired": paired, "peak_hold_force_n_poleheld": force or {g: [100.0, 120.0], FAMILY_NAME: [200.0] * 5},
            "summary": {g: {"improvement": {"scheduled rho, named": list(improvement)}, "named": {"mean": [0.9]}},
                        "scheduled rho": {"named": {"mean": [0.85]}}},
            "training_runs": [{"steps": 1000, "wall_s": 600.0}, {"steps": 1000, "wall_s": 900.0}],
            "campaign": {"compute_s": 36000.0, "trials": 30, "machine": "m"}}


def test_the_learners_targets_read_the_paired_bounds_against_their_thresholds():
    from snake_gym.comparison.learner_targets import learner_targets
    from snake_gym.comparison.names import FAMILY_NAME

    iv = "IV-A curvature compliance"
    good = {(FAMILY_NAME, "PoleClimb"): (0.98, 1.0, -0.04), (FAMILY_NAME, "PoleHeld"): (0.96, 0.96, -0.03),
            (FAMILY_NAME, "PoleWidening"): (0.9, 0.4, 0.2), (FAMILY_NAME, "PipeTransition"): (1.0, 0.7, 0.1),
            **{(b, s): (0.9, 0.88, -0.02) for b in (FAMILY_NAME, iv)
               for s in ("test_interpolation", "test_extrapolation", "test_pipe")}}
    record = _learners_record(good)
    lines = learner_targets(record)
    # every target has its row; PoleWideningTaper is no column of this record: not measured, so not met
    assert len(record["targets"]) == 9
    assert [t for t, met in record["targets"].items() if not met] == [
        "superior (lower bound > 0) to the single fixed rho on PoleWideningTaper"]
    assert any("PoleWideningTaper | not measured" in x for x in lines)
    good[(FAMILY_NAME, "PoleWideningTaper")] = (0.8, 0.5, 0.1)
    record = _learners_record(good)
    lines = learner_targets(record)
    assert all(record["targets"].values()) and len(record["targets"]) == 9
    assert lines[0] == "## The targets of issue 38, as measured"
    assert any("10-15 min of training each; the campaign so far: 10.0 h over 30 trials" in x for x in lines)
    # each target flips on its own bound
    flips = {(FAMILY_NAME, "PoleClimb"): (0.9, 1.0, -0.05),  # at the margin: not non-inferior
             (FAMILY_NAME, "PipeTransition"): (0.8, 0.7, 0.0),  # superiority needs > 0
             (iv, "test_pipe"): (0.8, 0.88, -0.06)}
    for key, value in flips.items():
        record = _learners_record({**good, key: value})
        learner_targets(record)
        failed = [t for t, met in record["targets"].items() if not met]
        assert len(failed) == 1, (key, failed)
    record = _learners_record(good, force={"learned: x_final": [150.0], FAMILY_NAME: [200.0]})
    learner_targets(record)
    assert [t for t, met in record["targets"].items() if not met] == [
        "on PoleHeld, peak force felt <= 0.7x the single fixed rho's, success non-inferior"]
    record = _learners_record(good, improvement=(0.6, 0.5, 0.7))
    learner_targets(record)
    (failed,) = [t for t, met in record["targets"].items() if not met]
    assert failed.startswith("ahead of the scheduled rho")
    # a table without the scheduled rho, IV-A or PoleHeld's force: those targets are rows, not met
    record = _learners_record({k: v for k, v in good.items() if k[0] != iv}, force={FAMILY_NAME: [200.0]})
    record["summary"].pop("scheduled rho")
    record["summary"]["learned: x_final"]["improvement"] = {}
    learner_targets(record)
    failed = [t for t, met in record["targets"].items() if not met]
    assert len(failed) == 5 and len(record["targets"]) == 9
    # PoleWidening's fixed rho fails most, so only PoleClimb and PoleHeld (>= 95 %) ask non-inferiority there
    record = _learners_record({**good, (FAMILY_NAME, "PoleHeld"): (0.5, 0.94, -0.5)})
    learner_targets(record)
    assert not record["targets"]["on PoleHeld, peak force felt <= 0.7x the single fixed rho's, success non-inferior"]
    assert record["targets"][next(t for t in record["targets"] if t.startswith("non-inferior"))]
