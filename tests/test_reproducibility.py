"""The reproducibility contract (docs/reproducibility.md): bit for bit on one machine with one set of
versions (tests/test_robustness.py); on another machine the same successes and falls (but in rare episodes),
and the return of an episode that does not fall within RETURN_TOLERANCE.  Another machine is played here by other floating-point kernels in
subprocesses (snake_gym.reproducibility)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from snake_gym.evaluation import evaluation_seeds
from snake_gym.provenance import blas, describe, stack
from snake_gym.reproducibility import RETURN_TOLERANCE, compare, kernel_variants, run_variant

ROOT = Path(__file__).resolve().parents[1]


def test_a_change_of_floating_point_kernel_keeps_the_conclusions():
    """A small evaluation under two kernels (on x86-64: OpenBLAS's Haswell kernel, and its Sandybridge kernel
    with numpy's AVX-512 loops off where the CPU has them): the same episodes succeed and fall, and every
    episode that does not fall returns within RETURN_TOLERANCE of the other run's.  The widening step is the chaotic task (its episodes
    move most between kernels), PoleHeld the one with a hand; a learned policy is among the three.  One seed: nine
    episodes under each kernel (two seeds took 60 s with ``-n 0`` beside other work, one 39 s)."""
    variants = kernel_variants()
    names = [next(iter(variants)), list(variants)[-1]]
    policies = ["IV-A curvature compliance", "best fixed rho", "learned: widening_ppo"]
    tasks = ["SnakeGym/PoleClimb-v2", "SnakeGym/PoleWidening-v2", "SnakeGym/PoleHeld-v2"]
    seeds = evaluation_seeds(1)
    with ThreadPoolExecutor(2) as pool:
        a, b = pool.map(lambda n: run_variant(variants[n], policies, tasks, seeds), names)
    if a["kernels"] == b["kernels"] and a["numpy_simd"] == b["numpy_simd"]:
        pytest.skip(f"this machine runs one floating-point kernel only ({a['kernels']}): nothing to compare")
    c = compare(a, b)
    assert len(a["episodes"]) == len(policies) * len(tasks) * len(seeds)
    assert c["success_flips"] == [] and c["fall_flips"] == [], c
    assert c["max_return_diff"] <= RETURN_TOLERANCE, c


def test_the_comparison_of_two_runs_sees_every_kind_of_difference():
    episodes = [{"policy": "p", "task": "t", "seed": s, "episode_return": r, "success": ok, "fell": fell}
                for s, r, ok, fell in ((0, 10.0, True, False), (1, 20.0, False, False), (2, -5.0, False, True))]
    same = compare({"episodes": episodes}, {"episodes": [dict(e) for e in episodes]})
    assert same["identical"] and same["max_return_diff"] == 0.0 and not same["success_flips"]
    moved = [dict(e) for e in episodes]
    moved[0].update(episode_return=10.25, success=False)
    moved[1].update(episode_return=19.0, fell=True)
    moved[2].update(episode_return=-45.0)
    c = compare({"episodes": episodes}, {"episodes": moved})
    assert not c["identical"] and c["success_flips"] == [("p", "t", 0)] and c["fall_flips"] == [("p", "t", 1)]
    assert c["max_return_diff"] == 0.25 and c["max_return_diff_fallen"] == 40.0  # a fall in either run counts
    with pytest.raises(ValueError, match="same episodes"):
        compare({"episodes": episodes}, {"episodes": episodes[:1]})


def test_the_stack_names_the_versions_and_the_kernel_a_process_runs(monkeypatch):
    s = stack()
    assert s["packages"]["numpy"] == np.__version__ and s["python"] == ".".join(map(str, sys.version_info[:3]))
    import sb3_contrib  # the headline's generalist is RecurrentPPO's: its package is part of what made a result

    assert s["packages"]["sb3_contrib"] == sb3_contrib.__version__
    assert s["blas"] and all(b["kernel"] and b["version"] for b in s["blas"]) and s["cpu"]["count"] >= 1
    assert np.__version__ in describe(s) and s["blas"][0]["kernel"] in describe(s)
    json.dumps(s)  # it goes into results files
    # one order whichever library a process loaded first (threadpoolctl lists them in load order)
    import threadpoolctl

    listed = blas()
    original = threadpoolctl.threadpool_info
    monkeypatch.setattr(threadpoolctl, "threadpool_info", lambda: original()[::-1])
    assert blas() == listed and [b["file"] for b in listed] == sorted(b["file"] for b in listed)
    if "OPENBLAS_CORETYPE" in next(iter(kernel_variants().values())):  # the kernel a child was given is the one it reports
        env = {**os.environ, **next(iter(kernel_variants().values()))}
        out = subprocess.run([sys.executable, "-c", "import json; from snake_gym.provenance import stack; "
                              "print(json.dumps(stack()))"], capture_output=True, text=True, env=env, cwd=ROOT,
                             check=True)
        child = json.loads(out.stdout)
        assert {b["kernel"] for b in child["blas"]} == {env["OPENBLAS_CORETYPE"]}


def test_the_committed_results_name_the_machine_and_versions_they_came_from():
    summary = json.loads((ROOT / "docs" / "evaluation" / "summary.json").read_text())
    tuned = json.loads((ROOT / "baselines" / "fixed_offsets.json").read_text())
    for record in (summary, tuned):
        s = record["stack"]
        assert s["packages"]["mujoco"] and s["blas"] and s["cpu"]["model"], record.get("command")
    assert summary["stack"]["packages"]["numpy"] in (ROOT / "docs" / "evaluation" / "summary.md").read_text()
