"""Benchmark: RecurrentPPO's training with sb3-contrib's step-by-step LSTM loop against
:class:`snake_gym.recurrent.SequenceLstmPolicy` (whole sequences through the LSTM), as the campaign trains it.

    python scripts/benchmark_recurrent.py [--updates 4] [--repeats 2] [--out outputs/benchmark_recurrent]

Each repeat trains the campaign's ``ppo_lstm`` entry (``snake_gym/hyperparams/campaign/ppo_lstm.yml``: 8
worlds of the family, rollouts of 2048 steps, 10 epochs of 256-step minibatches) for ``--updates`` rollouts
with each policy in turn, as a campaign trial trains (the thread vector env on every core, torch on one
thread), and times the run and, within it, PPO's updates.  Prints the steps/s of each and the ratio of the
medians, and writes them to ``--out`` (``benchmark_recurrent.json``).  The figures are this machine's, on an
idle machine only (the load average is printed).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import snake_gym  # noqa: E402
from snake_gym.atomic_files import write_text  # noqa: E402
from snake_gym.sweep.campaign import CONF  # noqa: E402
from snake_gym.training import load_hyperparams, train  # noqa: E402

STOCK = "sb3_contrib.common.recurrent.policies.RecurrentActorCriticPolicy"
SEQUENCE = "MlpLstmPolicy"  # the entries' name, which snake_gym.zoo makes the sequence policy


def timed_run(policy: str, steps: int, folder: Path) -> dict:
    """One training of the campaign's RecurrentPPO entry with ``policy``: its wall time and its updates'."""
    from sb3_contrib import RecurrentPPO

    hp = {**load_hyperparams(CONF / "ppo_lstm.yml", snake_gym.FAMILY_ID), "policy": policy}
    spent = []
    update = RecurrentPPO.train

    def timed_update(self):
        t = time.perf_counter()
        update(self)
        spent.append(time.perf_counter() - t)

    RecurrentPPO.train = timed_update
    try:
        t = time.perf_counter()
        meta = train(snake_gym.FAMILY_ID, "ppo_lstm", hp, folder, total_steps=steps, vec_env="thread",
                     num_threads=os.cpu_count() or 1, eval_freq=10**9, checkpoint_freq=10**9, progress=False)
        wall = time.perf_counter() - t
    finally:
        RecurrentPPO.train = update
    return {"steps": int(meta["steps"]), "wall_s": round(wall, 2), "update_s": round(sum(spent), 2),
            "steps_per_s": round(meta["steps"] / wall, 1)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--updates", type=int, default=4, help="rollouts of 2048 steps per run")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--out", default=str(ROOT / "outputs" / "benchmark_recurrent"))
    args = parser.parse_args(argv)
    if args.updates < 1 or args.repeats < 1:
        parser.error("--updates and --repeats must be >= 1")
    steps = 2048 * args.updates
    print(f"load average before: {os.getloadavg()}", flush=True)
    runs = {"sb3-contrib loop": [], "SequenceLstmPolicy": []}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):  # alternately, so that a change of load falls on both
            for name, policy in (("sb3-contrib loop", STOCK), ("SequenceLstmPolicy", SEQUENCE)):
                r = timed_run(policy, steps, Path(tmp) / f"{k}_{len(runs[name])}_{name[:3]}")
                runs[name].append(r)
                print(f"{name}: {r}", flush=True)
    load = os.getloadavg()
    print(f"load average after: {load}")
    med = {n: float(np.median([r["steps_per_s"] for r in rs])) for n, rs in runs.items()}
    upd = {n: float(np.median([r["update_s"] for r in rs])) for n, rs in runs.items()}
    print("\n| policy | steps/s (median) | PPO's updates, s (median) |\n|---|---|---|")
    for n in runs:
        print(f"| {n} | {med[n]:.0f} | {upd[n]:.1f} |")
    ratio = med["SequenceLstmPolicy"] / med["sb3-contrib loop"]
    print(f"\nSequenceLstmPolicy over sb3-contrib's loop: {ratio:.2f}x the steps/s ({steps} steps a run, "
          f"{args.repeats} repeats, {os.cpu_count()} cores)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "benchmark_recurrent.json", json.dumps(
        {"runs": runs, "median_steps_per_s": med, "ratio": round(ratio, 3), "steps": steps,
         "cpus": os.cpu_count(), "load_after": load}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
