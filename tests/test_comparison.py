"""The comparison over runs (snake_gym.comparison): the committed tables over runs made again from their
matrices, the columns, the names, the runs read through the sweep's store, the matrices, the targets."""

import copy
import json
import types
from pathlib import Path

import numpy as np
import pytest

import snake_gym
from baselines import fixed_selection, tuned_fixed_offsets
from snake_gym.comparison import fixed, generalist
from snake_gym.comparison.columns import columns, main_job_tasks, scaled_task
from snake_gym.comparison.names import (
    FAMILY_NAME,
    GENERALIST,
    PER_TASK_NAME,
    RENAMED,
    current_names,
    headline_generalist,
    headline_policies,
    main_job_policies,
)
from snake_gym.comparison.runs import describe_entry, runs_row, training_runs
from snake_gym.comparison.scores import median_run, run_episodes, score_matrices
from snake_gym.comparison.targets import targets
from snake_gym.envs.context import NAMED_CONTEXTS
from snake_gym.evaluation import Task
from snake_gym.learned import model_digest
from snake_gym.provenance import files_digest
from snake_gym.sweep.store import TrialStore

ROOT = Path(__file__).resolve().parents[1]
EVALUATION = ROOT / "docs" / "evaluation"


def same(a, b) -> bool:
    """Equal as JSON writes them (tuples as lists, every float to its last bit)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


# --------------------------------------------------------------------- the committed records, made again
def test_the_committed_generalist_tables_figures_come_again_from_its_matrices():
    """docs/evaluation/generalist.json (2508 s of episodes) keeps each row's runs x columns matrices; the
    library makes its normalised return, every aggregate with its bootstrap interval at the recorded seed, the
    probabilities of improvement and the targets again from them, to the last bit.  The per-context
    intervals need each run's episodes, which the record does not keep: their estimates (the mean of the runs'
    rates) are checked, the intervals are taken from the record (they come last from the generator, so
    nothing before them depends on them)."""
    committed = current_names(json.loads((EVALUATION / "generalist.json").read_text()))
    assert GENERALIST in committed["success"] and not set(RENAMED) & set(committed["success"])
    record = copy.deepcopy(committed)
    for derived in ("normalised_return_named", "summary", "targets"):
        record[derived] = None
    seeds = tuple(last - first + 1 for first, last in (record["seeds"]["PoleClimb"], record["seeds"]["PoleClimb x2"],
                                                       record["seeds"]["train"]))
    lines = generalist.report(record, seeds, tuned_fixed_offsets())
    for derived in ("normalised_return_named", "summary", "targets"):
        assert same(record[derived], committed[derived]), derived
    assert not all(record["targets"].values()) and any(record["targets"].values())
    for row, m in record["success"].items():
        for j, name in enumerate(record["columns"]):
            if name in record["per_context"].get(row, {}):
                assert record["per_context"][row][name][0] == pytest.approx(np.mean(np.asarray(m)[:, j]), abs=1e-12)
    text = (EVALUATION / "generalist.md").read_text()
    for line in lines[lines.index("| policy | runs | named | named x2 | physics step 1.25 ms | domain randomisation "
                                  "| train | test_interpolation | test_extrapolation |"):]:
        assert line.replace(GENERALIST, "learned: family PPO") in text


def test_the_shipped_generalist_is_the_median_run_of_the_committed_table_by_the_rule_it_was_shipped_under():
    record = current_names(json.loads((EVALUATION / "generalist.json").read_text()))
    shipped = json.loads((ROOT / "models" / "family_ppo" / "metadata.json").read_text())["generalist"]
    headlines = generalist.run_headlines(record)
    assert same(headlines, shipped["runs"])
    assert headlines[generalist.median_of(headlines)]["seed"] == shipped["chosen_seed"]
    assert shipped["rule"] == generalist.EVALUATION_SEED_RULE  # before the validation split (issue 35)


def test_the_committed_fixed_baselines_tables_figures_come_again_from_its_matrices():
    committed = json.loads((EVALUATION / "fixed_baselines.json").read_text())
    record = copy.deepcopy(committed)
    record["normalised_return_named"], record["summary"] = None, None
    lines = fixed.report(record, tuned_fixed_offsets(), committed["wall_s"])
    assert same(record["normalised_return_named"], committed["normalised_return_named"])
    assert same(record["summary"], committed["summary"])
    text = (EVALUATION / "fixed_baselines.md").read_text()
    assert all(line in text for line in lines[4:])  # every table line, below the provenance
    again = copy.deepcopy(committed)
    again["normalised_return_named"], again["summary"] = None, None
    assert fixed.markdown(again, fixed_selection(), tuned_fixed_offsets(), committed["wall_s"]) == text  # the whole page


# ------------------------------------------------------------------------------------------ the columns
def test_the_twice_duration_rows_are_the_scaled_contexts():
    cols = columns(["PoleClimb", "PoleTaper"], named_seeds=3, variant_seeds=2, splits=["test_extrapolation"],
                   split_seeds=1)
    assert [c.name for c in cols] == ["PoleClimb", "PoleTaper", "PoleClimb x2", "PoleTaper x2",
                                      "PoleClimb (physics step 1.25 ms)", "PoleTaper (physics step 1.25 ms)",
                                      "PoleClimb (domain randomisation)", "PoleTaper (domain randomisation)",
                                      "test_extrapolation"]
    twice = {c.context: c.task.kwargs["episode_duration"] for c in cols if c.group == "named x2"}
    for name, duration_s in twice.items():
        assert duration_s == NAMED_CONTEXTS[name].scaled(2.0).fixed_worlds()[0].duration_s
        assert duration_s == 2 * NAMED_CONTEXTS[name].fixed_worlds()[0].duration_s
    assert [len(c.seeds) for c in cols] == [3, 3, 2, 2, 2, 2, 2, 2, 1] and cols[0].seeds[0] == 100_000
    assert cols[-1].context is None and cols[-1].task.kwargs == {"contexts": "test_extrapolation"}
    assert scaled_task(Task("PoleHeld-v2", "SnakeGym/PoleHeld-v2"), 3.0).name == "PoleHeld-v2 x3"


def test_the_main_job_doubles_the_pole_tasks_only():
    named, every = main_job_tasks()
    assert {t.name for t in named} == {snake_gym.task_name(i) + i[-3:] for i in snake_gym.TASK_IDS}
    twice = every[len(named):]
    assert every[:len(named)] == named and len(twice) == 6
    assert all(t.name.endswith(" x2") and not t.env_id.startswith("SnakeGym/Pipe") for t in twice)


# -------------------------------------------------------------------------------------------- the names
def test_one_name_per_policy_the_headlines():
    headline = json.loads((EVALUATION / "headline" / "summary.json").read_text())
    # the generalist shipped before keeps its name (its rows over runs) and leaves the headline to its successor
    assert GENERALIST == "learned: family_ppo" and headline_generalist() == "learned: ppo_lstm_final"
    assert headline_generalist() in headline["summary"] and GENERALIST not in headline["summary"]
    assert GENERALIST in main_job_policies(ROOT / "models") and GENERALIST not in headline_policies(ROOT / "models")
    assert headline_generalist() in headline_policies(ROOT / "models")
    # the fixed baselines' table pairs both generalists (the committed one has only the first's rows)
    assert {(g, FAMILY_NAME) for g in (GENERALIST, headline_generalist())} <= set(fixed.FIXED_PAIRS)
    old = {"success": {"learned: family PPO": [[1.0]]},
           "summary": {FAMILY_NAME: {"improvement": {"learned: family PPO, named": [0.5, 0.4, 0.6]}}}}
    assert current_names(old) == {"success": {GENERALIST: [[1.0]]},
                                  "summary": {FAMILY_NAME: {"improvement": {f"{GENERALIST}, named": [0.5, 0.4, 0.6]}}}}


# ---------------------------------------------------------------------------------------------- the runs
def test_the_training_runs_are_the_stores_finished_family_trainings(tmp_path):
    def save(folder, tid, config, status="done", files=True):
        result = {"host": "h", "wall_s": 1.0, "code": "c", "records": [], "training": {"steps": 64},
                  "files": {"model.zip": b"model " + tid.encode(), "metadata.json": b"{}"} if files else {}}
        TrialStore(folder).save(tid, config, status, 1, [], result)

    family = {"kind": "train", "env_id": snake_gym.FAMILY_ID}
    save(tmp_path / "a", "seed1", {**family, "seed": 1})
    save(tmp_path / "a", "seed0", {**family, "seed": 0})
    save(tmp_path / "a", "failed", {**family, "seed": 2}, status="failed")
    save(tmp_path / "a", "climb", {"kind": "train", "env_id": "SnakeGym/PoleClimb-v2", "seed": 3})
    save(tmp_path / "a", "grid", {"kind": "grid", "seed": 4})
    save(tmp_path / "b", "nomodel", {**family, "seed": 5}, files=False)
    save(tmp_path / "b", "seed6", {**family, "seed": 6})
    (tmp_path / "b" / "trials" / "torn.json").write_text('{"id": "torn", "con')  # a half-written entry
    runs = training_runs([tmp_path / "a", tmp_path / "b"])
    assert [(r["seed"], r["trial"]) for r in runs] == [(0, "seed0"), (1, "seed1"), (6, "seed6")]
    assert runs[0]["model"] == tmp_path / "a" / "models" / "seed0" and runs[0]["training"] == {"steps": 64}
    with pytest.raises(SystemExit, match="a seed twice"):
        training_runs([tmp_path / "a", tmp_path / "a"])
    with pytest.raises(SystemExit, match="no finished training trial"):
        training_runs(tmp_path / "nothing")


def test_one_file_digest_of_names_and_bytes(tmp_path):
    (tmp_path / "m").mkdir()
    for name, data in (("model.zip", b"z"), ("metadata.json", b"{}"), ("learning_curve.csv", b"0,1")):
        (tmp_path / "m" / name).write_bytes(data)
    digest = model_digest(tmp_path / "m")
    assert digest == files_digest([tmp_path / "m" / "metadata.json", tmp_path / "m" / "model.zip"], tmp_path / "m")
    assert len(digest) == 16
    (tmp_path / "m" / "learning_curve.csv").write_bytes(b"0,2")  # not a model file
    assert model_digest(tmp_path / "m") == digest
    (tmp_path / "m" / "model.zip").write_bytes(b"y")
    assert model_digest(tmp_path / "m") != digest
    (tmp_path / "m" / "model.zip").rename(tmp_path / "m" / "other.zip")
    assert model_digest(tmp_path / "m") not in (digest, files_digest([tmp_path / "m" / "metadata.json",
                                                                     tmp_path / "m" / "other.zip"], tmp_path))


# ------------------------------------------------------------------------------------------ the matrices
def test_the_matrices_score_each_run_by_its_own_episodes():
    cols = columns(["PoleClimb"], named_seeds=2, variants=(), splits=["train"], split_seeds=2)
    ep = lambda s, r: types.SimpleNamespace(success=s, episode_return=r)  # noqa: E731
    episodes = {("a", "PoleClimb"): [ep(True, 1.0), ep(False, 3.0)], ("a", "train"): [ep(True, 0.0)] * 2,
                ("b", "PoleClimb"): [ep(False, 5.0)] * 2, ("b", "train"): [ep(False, 0.0), ep(True, 0.0)]}
    rows = {"runs": runs_row(["a", "b"]), "told": [lambda c, context: None if context is None else "b"],
            "absent": runs_row(["c"])}
    success = score_matrices(cols, episodes, rows)
    assert success["runs"].tolist() == [[0.5, 1.0], [0.0, 0.5]]
    assert success["told"][0, 0] == 0.0 and np.isnan(success["told"][0, 1]) and np.isnan(success["absent"]).all()
    returns = score_matrices(cols, episodes, rows, lambda r: r.episode_return)
    assert returns["runs"][:, 0].tolist() == [2.0, 5.0]
    assert [g.tolist() for g in run_episodes(cols, episodes, rows, "runs", 1)] == [[1.0, 1.0], [0.0, 1.0]]
    assert run_episodes(cols, episodes, rows, "told", 1) is None


def test_the_median_run_is_the_middle_score_with_ties_broken_by_the_normalised_return():
    assert median_run([0.2, 0.9, 0.5], [0, 0, 0]) == 2
    assert median_run([0.5, 0.5, 0.5], [3.0, 1.0, 2.0]) == 2
    assert median_run([0.4, 0.1, 0.3, 0.2], [0, 0, 0, 0]) == 3  # the lower median of four
    assert median_run([0.7], [0.0]) == 0


# ------------------------------------------------------------------------------------------- the targets
def _made_up_record(learned_held=1.0, learned_force=5.0, x2=0.9, p=(0.8, 0.6, 0.9)):
    """A record over PoleClimb and PoleHeld and one test split, as the table makes it, with chosen figures."""
    g, fam, per = GENERALIST, FAMILY_NAME, PER_TASK_NAME
    triple = lambda v, w=0.05: [v, max(v - w, 0.0), min(v + w, 1.0)]  # noqa: E731
    per_context = {g: {"PoleClimb": triple(1.0), "PoleHeld": triple(learned_held)},
                   fam: {"PoleClimb": triple(1.0), "PoleHeld": triple(0.9)},
                   per: {"PoleClimb": triple(1.0, 0.0), "PoleHeld": triple(1.0, 0.02)}}
    summary = {g: {"named": {"mean": triple(0.9)}, "named x2": {"mean": triple(x2)},
                   "test_interpolation": {"mean": triple(0.8)}, "train": {"mean": triple(0.85)},
                   "improvement": {f"{fam}, named": list(p)}},
               fam: {"test_interpolation": {"mean": triple(0.7)}}}
    cols = columns(["PoleClimb", "PoleHeld"], named_seeds=1, variant_seeds=1, splits=["test_interpolation"],
                   split_seeds=1)
    return {"columns": [c.name for c in cols], "groups": {c.name: c.group for c in cols},
            "per_context": per_context, "summary": summary,
            "peak_hold_force_n_poleheld": {g: [learned_force] * 2, per: [10.0] * 3},
            "training_runs": [{"steps": 1000, "wall_s": 100.0}, {"steps": 1000, "wall_s": 200.0}]}


def test_the_targets_are_met_or_missed_as_their_numbers_say():
    good = _made_up_record()
    targets(good)
    assert all(good["targets"].values()), good["targets"]

    def missed(record):
        targets(record)
        return sorted(k for k, v in record["targets"].items() if not v)

    # Below the family rho and the per-task rho on PoleHeld: gentler, but not at equal success.
    assert missed(_made_up_record(learned_held=0.5)) == sorted(
        k for k in good["targets"] if k.startswith(("success at least the best single", "within (or above)",
                                                     "on PoleHeld")))
    assert missed(_made_up_record(p=(0.8, 0.45, 0.9))) == [k for k in good["targets"] if k.startswith("P(improvement)")]
    assert missed(_made_up_record(x2=0.8)) == [k for k in good["targets"] if k.startswith("at twice the duration")]
    assert missed(_made_up_record(learned_force=7.5)) == [k for k in good["targets"] if k.startswith("on PoleHeld")]


def test_the_generalists_report_names_the_ids_its_runs_were_trained_on():
    from snake_gym.comparison.generalist import trained_on_text

    assert trained_on_text([{"env_id": "SnakeGym/PoleFamily-v1"}] * 2) == "`SnakeGym/PoleFamily-v1`"
    assert trained_on_text([{"env_id": "SnakeGym/PoleFamily-v0"}, {"env_id": "SnakeGym/PoleFamily-v1"}]) == \
        "`SnakeGym/PoleFamily-v0`, `SnakeGym/PoleFamily-v1`"
    assert "does not name the version" in trained_on_text([{"env_id": "SnakeGym/PoleFamily-v1"}, {}])
    committed = json.loads((EVALUATION / "generalist.json").read_text())
    assert trained_on_text(committed["training_runs"]) == "`SnakeGym/PoleFamily-v0`"
    assert "`SnakeGym/PoleFamily-v0`'s training distribution" in (EVALUATION / "generalist.md").read_text()


def test_a_policy_entry_is_described_by_what_it_computes_with_paths_relative_to_the_root(tmp_path):
    import functools

    from snake_gym.comparison.names import main_job_policies

    entries = main_job_policies(tmp_path / "no_models")
    inside = functools.partial(describe_entry, tmp_path / "models" / "family_ppo")  # a factory of a path
    described = {n: describe_entry(e, tmp_path) for n, e in {**entries, "x": inside}.items()}
    text = json.dumps(described)
    assert " at 0x" not in text and str(tmp_path) not in text, text
    assert described["x"][1] == ["models/family_ppo"]
    outside = describe_entry(functools.partial(describe_entry, "/elsewhere/m"), tmp_path)
    assert outside[1] == ["/elsewhere/m"]  # a path outside the root, as given
    assert describe_entry(inside)[1] == [str(tmp_path / "models" / "family_ppo")]  # no root: as given
    keyed = functools.partial(describe_entry, "SnakeGym/PoleClimb-v2", root=tmp_path / "m")
    assert describe_entry(keyed, tmp_path) == ["snake_gym.comparison.runs.describe_entry",
                                               ["SnakeGym/PoleClimb-v2"], [("root", "m")]]  # text kept as text
    assert describe_entry(keyed)[2] == [("root", tmp_path / "m")]  # the journals' fingerprint, as before
