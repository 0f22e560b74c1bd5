"""scripts/tune_fixed_offsets.py: the grid's winner per task, and ``--tasks`` merging into the shipped file.

The episodes are replaced by a score of the grid point (the physics of the real grid is checked in
``test_baselines.py``, which reruns the shipped winner on its own seeds); what is tested here is the
bookkeeping: which entry wins, what a merge keeps, and what it refuses.
"""

import importlib.util
import json
from pathlib import Path
from types import SimpleNamespace

import pytest

import snake_gym
from baselines import TUNED_FIXED_OFFSETS

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "tune_fixed_offsets.py"


@pytest.fixture
def tune(monkeypatch):
    spec = importlib.util.spec_from_file_location("tune_fixed_offsets", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    calls = []

    def fake_evaluate(policies, tasks, seeds, n_workers):
        """Every episode scores -(rho_a - 0.2)^2 - (rho_phi - 0.1)^2 + seed / 1e6, and succeeds where
        rho_phi >= 0.3 (the most successful point is not the best): both winners are known."""
        calls.append(list(tasks))
        return [SimpleNamespace(policy=name, task=tasks[0], record=SimpleNamespace(
                    episode_return=-(p.rho_a - 0.2) ** 2 - (p.rho_phi - 0.1) ** 2 + seed / 1e6,
                    success=p.rho_phi >= 0.3))
                for name, p in policies.items() for seed in seeds]

    monkeypatch.setattr(module, "evaluate", fake_evaluate)
    module.calls = calls
    return module


def test_tasks_merges_into_the_shipped_file_and_keeps_every_other_entry(tune, tmp_path):
    out = tmp_path / "fixed_offsets.json"
    out.write_text(TUNED_FIXED_OFFSETS.read_text())
    shipped = json.loads(out.read_text())
    tune.main(["--tasks", "SnakeGym/PoleWidening-v1", "--out", str(out)])
    merged = json.loads(out.read_text())
    assert tune.calls == [["SnakeGym/PoleWidening-v1"]]  # only the task asked for ran
    for task, entry in shipped["tasks"].items():
        if task != "SnakeGym/PoleWidening-v1":
            assert merged["tasks"][task] == entry
    assert {k: merged[k] for k in ("command", "commit", "seeds", "grid")} == \
        {k: shipped[k] for k in ("command", "commit", "seeds", "grid")}
    entry = merged["tasks"]["SnakeGym/PoleWidening-v1"]
    assert (entry["best"]["phase_reference"], entry["best"]["rho_a"], entry["best"]["rho_phi"]) in \
        {("estimate", 0.2, 0.1), ("command", 0.2, 0.1)}
    most = entry["most_successful"]  # success first, then the return: the point of rho_phi 0.314 nearest (0.2, 0.1)
    assert (most["rho_a"], most["rho_phi"], most["success_rate"]) == (0.2, 0.314, 1.0)
    assert entry["best"]["success_rate"] == 0.0 and entry["grid"][0]["successes"] == [False] * len(shipped["seeds"])
    assert len(entry["grid"]) == len(list(tune.tuning_grid())) and entry["tuned_by"]["command"].endswith(
        f"--tasks SnakeGym/PoleWidening-v1 --out {out}") and entry["tuned_by"]["wall_s"] >= 0
    assert not out.with_suffix(".tmp").exists()


def test_tasks_refuses_a_missing_file_or_other_seeds(tune, tmp_path):
    with pytest.raises(SystemExit, match="does not exist"):
        tune.main(["--tasks", "SnakeGym/PoleClimb-v1", "--out", str(tmp_path / "none.json")])
    out = tmp_path / "fixed_offsets.json"
    out.write_text(TUNED_FIXED_OFFSETS.read_text())
    before = out.read_text()
    with pytest.raises(SystemExit, match="seeds"):
        tune.main(["--tasks", "SnakeGym/PoleClimb-v1", "--seeds", "3", "--out", str(out)])
    assert out.read_text() == before and tune.calls == []


def test_a_full_run_tunes_every_id_into_a_fresh_file(tune, tmp_path):
    out = tmp_path / "fresh.json"
    tune.main(["--seeds", "1", "--out", str(out)])
    record = json.loads(out.read_text())
    assert set(record["tasks"]) == set(snake_gym.TASK_IDS) and record["seeds"] == [1000]
    assert all("tuned_by" not in entry for entry in record["tasks"].values()) and record["wall_s"] >= 0
    assert record["stack"]["packages"]["numpy"] and record["stack"]["blas"]  # the machine it was made on


def test_verify_records_the_machine_only_when_every_winner_reproduces(tune, tmp_path, capsys):
    out = tmp_path / "tuned.json"
    tune.main(["--seeds", "2", "--out", str(out)])
    made = json.loads(out.read_text())
    tune.main(["--verify", "--out", str(out)])  # the same (fake) physics: every winner identical
    verified = json.loads(out.read_text())
    assert verified["verified_on"]["stack"]["packages"]["numpy"] and f"{2 * len(snake_gym.TASK_IDS)} winners identical" in capsys.readouterr().out
    assert {k: v for k, v in verified.items() if k != "verified_on"} == made
    for change, word in ((1e-9, "within"), (10.0, "OUTSIDE")):  # a return moved, by a little and by a lot
        record = json.loads(json.dumps(made))
        record["tasks"]["SnakeGym/PoleHeld-v1"]["best"]["returns"][1] += change
        out.write_text(json.dumps(record))
        tune.main(["--verify", "--out", str(out)])
        printed = capsys.readouterr().out
        assert f"PoleHeld-v1|best: differs, {word} the reproducibility contract" in printed
        assert "is not changed" in printed and json.loads(out.read_text()) == record
