"""The fair selection of fixed baselines and its table over runs."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from baselines import TUNING_GRID, tuned_fixed_offsets, tuning_grid
from baselines.scheduled import ScheduledRho
from baselines.selection import check_independent, neighbourhood, selection_seeds, spread_text, winner, winners_spread
from snake_gym.comparison import fixed
from snake_gym.stats import wilson

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "fixed_baselines.py"


def test_the_neighbourhood_is_one_grid_step_either_way_in_each_offset():
    assert neighbourhood(("estimate", 0.1, 0.05)) == [
        ("estimate", a, p) for a in (0.05, 0.1, 0.15) for p in (0.02, 0.05, 0.1)]
    corner = neighbourhood({"phase_reference": "command", "rho_a": 0.0, "rho_phi": 0.025})
    assert corner == [("command", a, p) for a in (0.0, 0.05) for p in (0.025, 0.05)]
    assert set(neighbourhood(("estimate", 0.3, 0.4))) <= set(tuning_grid())
    assert len(TUNING_GRID["rho_a"]) == 6


def test_selection_runs_draw_disjoint_seeds_below_the_evaluation_seeds():
    seeds = [set(selection_seeds(run, 16)) for run in range(5)]
    assert all(not a & b for i, a in enumerate(seeds) for b in seeds[i + 1:])
    assert max(max(s) for s in seeds) < 100_000
    assert selection_seeds(0, 6) == tuned_fixed_offsets()["seeds"]  # run 0 of the per-task rho is the grid search
    with pytest.raises(ValueError):
        selection_seeds(-1, 3)
    with pytest.raises(ValueError, match="validation seeds"):
        selection_seeds(49, 16)  # 50000 up are the validation seeds
    with pytest.raises(ValueError):
        selection_seeds(0, 1001)  # would run into the next run's seeds


def test_the_winners_spread_counts_distinct_winners_and_the_offsets_range():
    def run(reference, rho_a, rho_phi):
        return {"winner": {"phase_reference": reference, "rho_a": rho_a, "rho_phi": rho_phi}}

    runs = [run("estimate", 0.1, 0.314), run("estimate", 0.05, 0.2), run("estimate", 0.1, 0.314),
            run("command", 0.15, 0.1)]
    spread = winners_spread(runs)
    assert spread["runs"] == 4 and spread["distinct"] == 3
    assert spread["winners"] == {"estimate:0.1:0.314": 2, "estimate:0.05:0.2": 1, "command:0.15:0.1": 1}
    assert spread["rho_a"] == [0.05, 0.15] and spread["rho_phi"] == {"estimate": [0.2, 0.314], "command": [0.1, 0.1]}
    assert spread_text(spread).startswith("3 distinct winners of 4 runs: estimate:0.1:0.314 x2, ")
    with pytest.raises(ValueError):
        winners_spread([])


def test_a_record_of_neighbourhood_runs_cannot_be_resumed():
    check_independent([{"run": 0, "searched": "the grid"}, {"run": 1, "searched": "the grid"}], "x")
    check_independent([{"run": 0, "searched": "the grid (baselines/fixed_offsets.json)"}], "x")
    with pytest.raises(ValueError, match="run 1 searched .the neighbourhood"):
        check_independent([{"run": 0, "searched": "the grid"},
                           {"run": 1, "searched": "the neighbourhood of run 0's winner estimate:0.1:0.314"}], "x")


def test_the_winner_is_chosen_by_success_then_return():
    rows = [{"success_rate": 0.5, "mean_return": 300.0}, {"success_rate": 1.0, "mean_return": 10.0},
            {"success_rate": 1.0, "mean_return": 20.0}]
    assert winner(rows) is rows[2]


def test_the_wilson_interval_is_the_hand_computed_one():
    # 3 of 6 at z = 1.96: centre (0.5 + z^2 / 12) / (1 + z^2 / 6) = 0.5, half-width 0.3124
    assert wilson(3, 6) == pytest.approx((0.18762, 0.81238), abs=1e-5)
    assert wilson(0, 6) == pytest.approx((0.0, 0.39033), abs=1e-5) and wilson(6, 6)[1] == pytest.approx(1.0)


def test_the_return_agrees_with_success_only_inside_the_wilson_interval():
    def point(rho_a, success_rate, mean_return, successes=None):
        return {"phase_reference": "estimate", "rho_a": rho_a, "rho_phi": 0.05, "success_rate": success_rate,
                "mean_return": mean_return, **({"successes": successes} if successes else {})}

    def agrees(best_rate):
        most = point(0.1, 1.0, 200.0, [True] * 6)
        tuned = {"seeds": list(range(1000, 1006)), "tasks": {"SnakeGym/PoleClimb-v2": {
            "best": point(0.2, best_rate, 250.0), "most_successful": most,
            "grid": [most, point(0.2, best_rate, 250.0)]}}}
        row = [line for line in fixed.grid_agreement(tuned).splitlines() if line.startswith("| PoleClimb-v2 |")]
        return row[0].rsplit("|", 2)[1].strip()

    assert agrees(5 / 6) == "yes" and agrees(0.5) == "NO"  # the interval of 6 of 6 is [0.61, 1]


def test_the_tables_columns_and_groups():
    cols = fixed.fixed_columns(["PoleClimb", "PoleHeld"], 10, 20)
    assert [c.name for c in cols] == ["PoleClimb", "PoleHeld", "PoleClimb x2", "PoleHeld x2", "test_interpolation",
                                      "test_extrapolation", "test_pipe"]
    assert [fixed.group_of(c.name) for c in cols] == [c.group for c in cols]
    assert [len(c.seeds) for c in cols] == [10, 10, 10, 10, 20, 20, 20]
    assert cols[-1].task.kwargs == {"contexts": "test_pipe"} and cols[-1].context is None


def test_select_then_table_end_to_end_on_a_small_budget(tmp_path):
    selection = tmp_path / "selection.json"
    common = ["--tasks", "PoleClimb", "--workers", "1", "--selection", str(selection)]
    run = subprocess.run([sys.executable, str(SCRIPT), "select", "--episodes", "1", "--runs", "2", "--points", "2",
                          "--per-task-seeds", "1", *common], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    record = json.loads(selection.read_text())
    assert [r["run"] for r in record["family"]["runs"]] == [0, 1]
    assert record["family"]["runs"][0]["budget"] == {"points": 2, "episodes_per_point": 1, "episodes": 2}
    # every run searched the whole (here: the first two points of the) grid on its own draws
    assert [r["searched"] for r in record["family"]["runs"]] == ["the grid", "the grid"]
    assert [len(r["rows"]) for r in record["family"]["runs"]] == [2, 2]
    assert record["family"]["runs"][1]["seeds"] == [2000, 2000]
    assert record["family"]["spread"]["runs"] == 2
    climb = record["per_task"]["SnakeGym/PoleClimb-v2"]["runs"]
    shipped = tuned_fixed_offsets()["tasks"]["SnakeGym/PoleClimb-v2"]["most_successful"]
    assert climb[0]["winner"]["rho_phi"] == shipped["rho_phi"] and climb[1]["seeds"] == [2000, 2000]
    assert climb[1]["searched"] == "the grid" and record["per_task"]["SnakeGym/PoleClimb-v2"]["spread"]["runs"] == 2
    again = subprocess.run([sys.executable, str(SCRIPT), "select", "--episodes", "1", "--runs", "2", "--points",
                            "2", "--per-task-seeds", "1", *common], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and "family run" not in again.stdout  # resumed: nothing left to run
    out = tmp_path / "table"
    (tmp_path / "no_models").mkdir()
    fits = tmp_path / "fits"  # two finished fits of the scheduled rho, each a constant law (a fixed rho)
    for k, rho in enumerate(((0.05, 0.05), (0.1, 0.05))):
        law = ScheduledRho.constant(*rho, phase_reference="command")
        (fits / f"fit-{k}").mkdir(parents=True)
        (fits / f"fit-{k}" / "fit.json").write_text(json.dumps({
            "config": {"fit": k, "phase_reference": "command"}, "done": True,
            "final": {"theta": law.theta.ravel().tolist()}}))
    table = subprocess.run([sys.executable, str(SCRIPT), "table", "--seeds", "1", "--test-seeds", "1", "--out",
                            str(out), "--models", str(tmp_path / "no_models"), "--schedule-fits", str(fits), *common],
                           capture_output=True, text=True, timeout=600)
    assert table.returncode == 0, table.stderr
    result = json.loads((out / "fixed_baselines.json").read_text())
    assert result["columns"] == ["PoleClimb", "PoleClimb x2", "test_interpolation", "test_extrapolation", "test_pipe"]
    assert result["runs"]["fixed rho (family)"] == 2 and result["runs"]["IV-B position compliance"] == 1
    per_task = result["success"]["fixed rho (per task)"]
    assert per_task[0][2] is None or per_task[0][2] != per_task[0][2]  # no entry on the test splits (NaN)
    text = (out / "fixed_baselines.md").read_text()
    assert "Does the return rank as success does?" in text and (out / "fixed_baselines_profile.png").exists()
    # each run's successes seed by seed, and the paired verdicts over runs made from them
    assert len(result["outcomes"]["fixed rho (family)"]["PoleClimb"]["runs"]) == 2
    assert result["outcomes"]["fixed rho (per task)"]["PoleClimb"]["seeds"] == [100000]
    assert [len(run) for run in result["outcomes"]["fixed rho (per task)"]["PoleClimb"]["runs"]] == [1, 1]
    assert "test_interpolation" not in result["outcomes"]["fixed rho (per task)"]
    assert set(result["paired"]) == {"fixed rho (family) vs fixed rho (per task)",
                                     "IV-A curvature compliance vs fixed rho (family)",
                                     "scheduled rho vs fixed rho (family)"}  # no generalist here
    assert result["runs"]["scheduled rho"] == 2 and len(result["success"]["scheduled rho"][0]) == 5
    assert "success, test_pipe (IQM; mean)" in text
    assert result["paired"]["scheduled rho vs fixed rho (family)"]["PoleClimb"]["runs"] == [2, 2]
    assert result["paired"]["fixed rho (family) vs fixed rho (per task)"]["PoleClimb"]["runs"] == [2, 2]
    assert "## Paired verdicts over runs" in text and "(ceiling " in text
    assert result["learned"] == {} and "## Learned policies" not in text
    # the same table made by extending a record that lacks the scheduled rho and test_pipe: equal, cell for cell
    base = _without(result, row="scheduled rho", column="test_pipe")
    (tmp_path / "base.json").write_text(json.dumps(base))
    extended_out = tmp_path / "extended"
    extend = subprocess.run([sys.executable, str(SCRIPT), "table", "--seeds", "1", "--test-seeds", "1", "--out",
                             str(extended_out), "--models", str(tmp_path / "no_models"), "--schedule-fits", str(fits),
                             "--extend", str(tmp_path / "base.json"), *common],
                            capture_output=True, text=True, timeout=600)
    assert extend.returncode == 0, extend.stderr
    extended = json.loads((extended_out / "fixed_baselines.json").read_text())
    for key in ("columns", "seeds", "runs", "outcomes", "winners", "paired", "summary"):
        assert extended[key] == result[key], key
    for key in ("success", "mean_return", "normalised_return_named"):
        assert json.dumps(extended[key]) == json.dumps(result[key]), key  # NaN where the full table has NaN
    taken = extended["taken"]["cells"]
    assert "scheduled rho" not in taken and "test_pipe" not in taken["IV-A curvature compliance"]
    assert taken["fixed rho (family)"] == ["PoleClimb", "PoleClimb x2", "test_interpolation", "test_extrapolation"]
    assert extended["taken"]["checked"]["fixed rho (per task)"] == "PoleClimb"
    assert extended["extends"][-1]["commit"] == result["commit"]
    assert "It extends the record made by" in (extended_out / "fixed_baselines.md").read_text()
    # a record whose cell is not what this code plays is refused before any other episode
    wrong = json.loads(json.dumps(base))
    wrong["mean_return"]["IV-B position compliance"][0][0] += 1.0
    (tmp_path / "wrong.json").write_text(json.dumps(wrong))
    refused = subprocess.run([sys.executable, str(SCRIPT), "table", "--seeds", "1", "--test-seeds", "1", "--out",
                              str(tmp_path / "refused"), "--models", str(tmp_path / "no_models"), "--schedule-fits",
                              str(fits), "--extend", str(tmp_path / "wrong.json"), *common],
                             capture_output=True, text=True, timeout=600)
    assert refused.returncode != 0 and "'IV-B position compliance' on 'PoleClimb'" in refused.stderr
    assert not (tmp_path / "refused").exists()


def _without(record: dict, *, row: str, column: str) -> dict:
    """A table's record as if made without ``row`` and ``column`` (an older record to extend)."""
    out = json.loads(json.dumps(record))
    j = out["columns"].index(column)
    del out["columns"][j], out["seeds"][column]
    for key in ("runs", "success", "mean_return", "outcomes", "normalised_return_named", "summary"):
        out[key].pop(row, None)
    for key in ("success", "mean_return"):
        for runs in out[key].values():
            for run in runs:
                del run[j]
    for cells in out["outcomes"].values():
        cells.pop(column, None)
    return out


def test_a_record_of_another_stack_is_not_extended():
    record = {"stack": {"python": "3.11.7", "packages": {"mujoco": "4.1.0"}, "blas": [], "numpy_simd": [],
                        "torch_cpu_capability": None, "cpu": {}}}
    now = {**record["stack"], "packages": {"mujoco": "4.2.0"}, "platform": "another kernel build"}
    with pytest.raises(SystemExit, match="packages differ"):
        fixed.known_cells(record, [], {}, {"family": {"runs": []}, "per_task": {}}, now)
    # the BLAS libraries in another order (the order they were loaded in) are the same stack
    a, b = {"library": "openblas", "version": "0.3.30"}, {"library": "openblas", "version": "0.3.31"}
    record["stack"]["blas"] = [a, b]
    same = {**record["stack"], "blas": [b, a]}
    assert fixed.known_cells(record, [], {}, {"family": {"runs": []}, "per_task": {}}, same) == {}
    # a package recorded only since (sb3-contrib) is not a difference; one the record names and lacks now is
    more = {**same, "packages": {"mujoco": "4.1.0", "sb3_contrib": "2.9.2"}}
    assert fixed.known_cells(record, [], {}, {"family": {"runs": []}, "per_task": {}}, more) == {}
    record["stack"]["packages"]["sb3_contrib"] = "2.9.2"
    with pytest.raises(SystemExit, match="packages differ"):
        fixed.known_cells(record, [], {}, {"family": {"runs": []}, "per_task": {}},
                          {**same, "packages": {"mujoco": "4.1.0"}})


def test_every_committed_selection_run_searched_the_whole_grid_on_seeds_of_its_own():
    from baselines import fixed_selection

    record = fixed_selection()
    family = record["family"]["runs"]
    assert len(family) == 5
    entries = [family, *(e["runs"] for e in record["per_task"].values())]
    grid = len(list(tuning_grid()))
    for runs in entries:
        check_independent(runs, "baselines/fixed_selection.json")
        assert all(r["budget"]["points"] == grid for r in runs)
        starts = [r["seeds"][0] for r in runs]
        assert len(set(starts)) == len(starts)  # each run on its own seeds
    assert record["family"]["spread"] == winners_spread(family)
    for entry in record["per_task"].values():
        assert entry.get("spread", winners_spread(entry["runs"])) == winners_spread(entry["runs"])
    # every named task has its five runs, run 0 the grid search and runs 1-4 the whole grid again
    from baselines.selection import SELECTION_RUNS

    assert len(record["per_task"]) == 9
    assert all([r["run"] for r in e["runs"]] == list(range(SELECTION_RUNS)) for e in record["per_task"].values())


def test_render_without_a_record_says_what_to_run(tmp_path):
    """``render`` (the report again from a record; the Markdown itself is ``fixed.markdown``, which
    ``tests/test_comparison.py`` checks against the committed record) refuses a folder with no record."""
    missing = subprocess.run([sys.executable, str(SCRIPT), "render", "--out", str(tmp_path / "none")],
                             capture_output=True, text=True, timeout=300)
    assert missing.returncode != 0 and "run `table` first" in missing.stderr


def test_the_tables_evaluations_resume_from_their_journals(tmp_path, monkeypatch):
    from baselines import FixedOffsets

    cols = fixed.fixed_columns(["PoleClimb"], 1, 1)[:1]
    policies = {"a": FixedOffsets(0.05, 0.05, phase_reference="command")}
    needed = {("a", "PoleClimb")}
    first: dict = {}
    fixed._play(policies, cols, needed, 1, first, tmp_path)
    (path,) = tmp_path.glob("fixed-*.journal")
    assert path == fixed.journal_path(tmp_path, policies, [cols[0].task], list(cols[0].seeds))[0]
    played = []
    real = fixed.evaluate

    def counting(policies, tasks, seeds, **kw):
        played.append(len(kw["journal"].entries))
        return real(policies, tasks, seeds, **kw)

    monkeypatch.setattr(fixed, "evaluate", counting)
    again: dict = {}
    fixed._play(policies, cols, needed, 1, again, tmp_path)
    assert played == [1]  # the episode was in the journal: not played again
    assert [r.episode_return for r in again[("a", "PoleClimb")]] == [r.episode_return for r in first[("a", "PoleClimb")]]
    other = {"a": FixedOffsets(0.1, 0.05, phase_reference="command")}  # another policy under the same name
    assert fixed.journal_path(tmp_path, other, [cols[0].task], [100000])[0] != path
