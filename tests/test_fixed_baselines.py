"""The fair selection of fixed baselines and its table over runs."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from baselines import TUNING_GRID, tuned_fixed_offsets, tuning_grid
from baselines.selection import neighbourhood, selection_seeds, winner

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


def test_the_winner_is_chosen_by_success_then_return():
    rows = [{"success_rate": 0.5, "mean_return": 300.0}, {"success_rate": 1.0, "mean_return": 10.0},
            {"success_rate": 1.0, "mean_return": 20.0}]
    assert winner(rows) is rows[2]


def test_select_then_table_end_to_end_on_a_small_budget(tmp_path):
    selection = tmp_path / "selection.json"
    common = ["--tasks", "PoleClimb", "--workers", "1", "--selection", str(selection)]
    run = subprocess.run([sys.executable, str(SCRIPT), "select", "--episodes", "1", "--runs", "2", "--points", "2",
                          "--per-task-seeds", "1", *common], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    record = json.loads(selection.read_text())
    assert [r["run"] for r in record["family"]["runs"]] == [0, 1]
    assert record["family"]["runs"][0]["budget"] == {"points": 2, "episodes_per_point": 1, "episodes": 2}
    climb = record["per_task"]["SnakeGym/PoleClimb-v1"]["runs"]
    shipped = tuned_fixed_offsets()["tasks"]["SnakeGym/PoleClimb-v1"]["most_successful"]
    assert climb[0]["winner"]["rho_phi"] == shipped["rho_phi"] and climb[1]["seeds"] == [2000, 2000]
    again = subprocess.run([sys.executable, str(SCRIPT), "select", "--episodes", "1", "--runs", "2", "--points",
                            "2", "--per-task-seeds", "1", *common], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and "family run" not in again.stdout  # resumed: nothing left to run
    out = tmp_path / "table"
    (tmp_path / "no_models").mkdir()
    table = subprocess.run([sys.executable, str(SCRIPT), "table", "--seeds", "1", "--test-seeds", "1", "--out",
                            str(out), "--models", str(tmp_path / "no_models"), *common], capture_output=True,
                           text=True, timeout=600)
    assert table.returncode == 0, table.stderr
    result = json.loads((out / "fixed_baselines.json").read_text())
    assert result["columns"] == ["PoleClimb", "PoleClimb x2", "test_interpolation", "test_extrapolation"]
    assert result["runs"]["fixed rho (family)"] == 2 and result["runs"]["IV-B position compliance"] == 1
    per_task = result["success"]["fixed rho (per task)"]
    assert per_task[0][2] is None or per_task[0][2] != per_task[0][2]  # no entry on the test splits (NaN)
    text = (out / "fixed_baselines.md").read_text()
    assert "Does the return rank as success does?" in text and (out / "fixed_baselines_profile.png").exists()
