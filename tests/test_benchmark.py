"""scripts/benchmark.py runs end to end and writes its table and JSON (figures are not checked: speed is a
benchmark's business, not a test's)."""

import importlib
import json
import math
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "benchmark.py"


def test_benchmark_writes_every_figure(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(SCRIPT.parent))  # importable by name: its subprocesses import it again
    benchmark = importlib.import_module("benchmark")
    benchmark.main(["--seconds", "0.5", "--repeats", "1", "--vector-window", "0.1", "--vector-rounds", "1",
                    "--vector-ns", "2", "3", "--memory-worlds", "3", "--ppo-steps", "1024", "--out", str(tmp_path)])
    results = json.loads((tmp_path / "benchmark.json").read_text())
    table = (tmp_path / "benchmark.md").read_text()
    for key in ("raw_mj_step", "env_step", "env_step_unwrapped", "ekf_step", "reset", "random_policy", "ant_v5",
                "subproc_vec_env", "peak_rss_mb", "mujoco_timers_us_per_physics_step", "pipe_against_pole"):
        assert key in results
    positive = [results["raw_mj_step"]["real_time_factor"], results["env_step"]["over_raw"],
                results["reset"]["cached_ms"], results["reset"]["first_at_phase_ms"],
                results["random_policy"]["steps_per_s"], results["subproc_vec_env"]["2_workers_steps_per_s"],
                results["peak_rss_mb"]["one_env"], results["ant_v5"]["steps_per_s"],
                results["mujoco_timers_us_per_physics_step"]["constraint"]]
    pipe = results["pipe_against_pole"]
    positive += [pipe[w][k] for w in ("pole", "pipe") for k in ("raw_us_per_physics_step", "env_step_us",
                                                                "collision_us_per_physics_step", "mean_contacts")]
    assert pipe["pipe"]["geoms"] > pipe["pole"]["geoms"] and "inside a pipe against the pole" in table
    assert all(math.isfinite(v) and v > 0 for v in positive)
    # the settle is 1 s of physics (400 steps); restoring it is one forward pass
    assert results["reset"]["cached_ms"] < results["reset"]["first_at_phase_ms"]
    assert table.count("\n| ") >= 16 and "Ant-v5" in table and results["subproc_vec_env"]["pipe_round_trip_us"] > 0
    vector = results["vector"]
    assert set(vector["scaling"]) == {"2", "3"}
    assert all(x["thread_steps_per_s"] > 0 and x["subproc_steps_per_s"] > 0 for x in vector["scaling"].values())
    assert all(vector["profile"][n]["parts_us"]["physics"] > 0 for n in ("2", "8"))
    memory = vector["memory_mb"]
    assert memory["worlds"] == 3 and min(memory["thread_1"], memory["thread_3"], memory["family_3"]) > 50
    assert math.isfinite(memory["thread_per_added_world"]) and math.isfinite(memory["family_per_added_world"])
    assert results["ppo_training"]["steps"] == 1024 and results["ppo_training"]["thread_s"] > 0
    assert "thread vector env, 3 worlds" in table and "PPO, 1024 steps" in table
