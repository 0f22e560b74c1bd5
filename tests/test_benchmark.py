"""The benchmark measures what it says it does: its raw replay is the environment's own physics, its profile of
the step's parts changes no episode, its table marks each goal by the figure, and ``scripts/benchmark.py`` runs
end to end.  (How fast anything is, is the benchmark's output, never a test's assertion.)"""

import copy
import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from snake_gym.benchmarking import GOALS, TASK
from snake_gym.benchmarking.single import paper_action, record_constant, time_raw
from snake_gym.benchmarking.table import markdown

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "benchmark.py"


def test_the_raw_replay_is_the_environments_own_physics():
    """``time_raw`` replays the commands ``record_constant`` recorded, from the state after reset: it must end
    in the very state the environment reached, or the raw row would time other physics than the env's."""
    env = gym.make(TASK)
    u = env.unwrapped
    state, ctrls, thetas = record_constant(env, 40)
    reached = u.data.qpos.copy(), u.data.qvel.copy()
    assert ctrls.shape == (40, u.model.nu) and thetas.shape == (40, u.sim.gait.n_joints)
    time_raw(env, state, ctrls)
    assert np.array_equal(u.data.qpos, reached[0]) and np.array_equal(u.data.qvel, reached[1])
    time_raw(env, state, ctrls[:-1])  # one command short: somewhere else
    assert not np.array_equal(u.data.qpos, reached[0])


def test_timing_the_steps_parts_changes_no_episode():
    def rollout(part_times):
        env = gym.make(TASK).unwrapped
        env.part_times = part_times
        obs, _ = env.reset(seed=3)
        action = paper_action(env)
        out = [obs]
        for _ in range(30):
            out.append(env.step(action)[0])
        return np.array(out)

    times = {"begin": 0.0, "physics": 0.0, "end": 0.0}
    assert np.array_equal(rollout(None), rollout(times))
    assert all(v > 0 for v in times.values())  # each part was timed


#: The tests of the command line's one run share a worker, so that the run (a module fixture) is made once.
ONE_RUN = pytest.mark.xdist_group("benchmark_command_line")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """One run of the command line at tiny sizes, without the vector rows and PPO's trainings (its JSON and
    table; :func:`test_the_vector_measurements_time_every_world` covers those)."""
    out = tmp_path_factory.mktemp("benchmark")
    done = subprocess.run([sys.executable, str(SCRIPT), "--seconds", "0.5", "--repeats", "1", "--vector-rounds", "0",
                           "--ppo-steps", "0", "--family-resets", "3", "--family-episodes", "1", "--out", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads((out / "benchmark.json").read_text()), (out / "benchmark.md").read_text()


@ONE_RUN
def test_the_command_line_writes_every_row(results):
    record, table = results
    assert record["setup"]["steps"] == 10 and record["setup"]["task"] == TASK  # 0.5 s at 20 Hz
    assert record["family_reset"]["resets"] == 3 and record["family_reset"]["episodes_stepped"] == 1
    assert "vector" not in record and "ppo_training" not in record  # asked for none
    assert record["pipe_against_pole"]["pipe"]["geoms"] > record["pipe_against_pole"]["pole"]["geoms"]
    assert markdown(record) in table and "Measured on" in table


def test_the_vector_measurements_time_every_world():
    from snake_gym.benchmarking.vectors import batched_end_gain, vector_profile, vector_scaling
    from snake_gym.vector import BATCHED_END_FROM

    scaling = vector_scaling(0.05, 1, ns=(2,))
    assert set(scaling) == {"2"} and scaling["2"]["threads"] == 2
    profile = vector_profile(20, ns=(2,))
    assert set(profile) == {"cores", "alone_us", "2"} and profile["2"]["batched_end"] is False
    gain = batched_end_gain(0.05, 2, ns=(3,))  # both ways timed in one vector env
    assert gain["default_from"] == BATCHED_END_FROM and gain["3"]["together_steps_per_s"] > 0
    q1, q3 = gain["3"]["quartiles"]  # of the per-round ratios, whose median is the figure
    assert gain["3"]["apart_steps_per_s"] > 0 and q1 <= gain["3"]["together_over_apart"] <= q3
    for parts in (profile["alone_us"], profile["2"]["parts_us"]):  # each part timed, in every world
        assert set(parts) == {"begin", "physics", "end"} and min(parts.values()) > 0


@ONE_RUN
def test_the_table_marks_each_goal_by_its_figure(results):
    record, _ = results

    def row(r, label):
        return next(line for line in markdown(r).splitlines() if label in line)

    r = copy.deepcopy(record)
    r["env_step"]["real_time_factor"], r["env_step"]["over_raw"] = GOALS["env_rtf"] + 1, GOALS["env_over_raw"] - 0.01
    assert "| met" in row(r, "`env.step` through `gym.make`")
    r["env_step"]["over_raw"] = GOALS["env_over_raw"] + 0.01
    assert "NOT met" in row(r, "`env.step` through `gym.make`")
    r["reset"]["cached_ms"] = GOALS["reset_ms"] + 1
    assert "NOT met" in row(r, "`reset`, settled state restored")
    parts = {"begin": 30.0, "physics": 800.0, "end": 300.0}
    r["vector"] = {"scaling": {"2": {"threads": 2, "thread_steps_per_s": 900.0, "thread_over_one": 1.7,
                                     "subproc_steps_per_s": 600.0, "subproc_over_one": 1.1,
                                     "thread_over_subproc": 1.5}},
                   "profile": {"cores": 2, "alone_us": parts, "2": {"parts_us": parts, "bound_over_one": 1.4}},
                   "memory_mb": {"worlds": 16, "thread_1": 100.0, "thread_16": 130.0,
                                 "thread_per_added_world": GOALS["mb_per_world"] - 1, "family_1": 120.0,
                                 "family_16": 500.0, "family_per_added_world": GOALS["mb_per_world"] + 5}}
    assert "| met" in row(r, "thread vector env, 2 worlds")  # 1.7x one >= 1.6 and 1.5x subproc >= 1.3
    r["vector"]["scaling"]["2"]["thread_over_one"] = GOALS["thread_2_over_one"] - 0.1
    assert "NOT met" in row(r, "thread vector env, 2 worlds")
    assert "| met" in row(r, "peak RSS, thread vector env") and "NOT met" in row(r, "the same on the family")
    r["vector"]["profile"]["16"] = {"parts_us": parts, "bound_over_one": 1.9, "batched_end": True}
    r["vector"]["batched_end"] = {"default_from": 16, "16": {"together_over_apart": 1.07, "quartiles": [0.97, 1.1],
                                                              "together_steps_per_s": 1.0, "apart_steps_per_s": 1.0}}
    assert "30 + 800 + 300 us: at best 1.90x" in row(r, "16-world thread vector env (their steps ending together)")
    assert "1.07x (quartiles 0.97-1.10)" in row(r, "16 worlds' steps ending together")
