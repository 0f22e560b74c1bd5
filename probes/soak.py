"""Soak benchmark: many environment steps with random actions and resets across every task, to find leaks,
warnings and exceptions that short tests miss.

    python probes/soak.py [--steps 100000] [--modes nominal randomized] [--seed 0] [--out outputs/soak]

For each mode it builds one environment of every registered id (``snake_gym.ENV_IDS``) and steps them in
turn, 100 steps at a time, until ``--steps`` steps in all have been taken in that mode.  Each episode is, at
random, one of two kinds: *random* (actions uniform in ``[-1.5, 1.5]^2``, so a third of the components lie
outside the action space and are clipped and counted; the robot soon falls) or *climbing* (the paper's IV-B
action plus Gaussian noise of standard deviation 0.3, clipped the same way; long episodes that reach the time
limit).  One step in 500 is first sent a non-finite action (NaN or inf), which must be refused with a
``ValueError`` and leave the episode running.  An episode that ends (fell, truncated, unstable physics, filter
failure) is reset with the next seed.  Modes:

* ``nominal``: the registered tasks as they are (a reset after the first at a start phase restores the
  settled state);
* ``randomized``: ``domain_randomization=True`` (friction, encoder noise, feedback rate, the robot's mass,
  damping and gain, and the pole's diameter on PoleClimb): every reset builds and settles a new MuJoCo world.

It records, per mode: steps, episodes, resets and how episodes ended; steps/s; the resident memory (RSS,
from ``/proc/self/status``) at the start (after building the environments), every 10 % of the run and at the
end; the peak (``ru_maxrss``); every Python warning (category and message, counted); and every exception
other than the expected ``ValueError`` for a non-finite action (type, message, the step), which the run
survives by resetting that environment.  It prints a Markdown table and writes ``soak.md`` and ``soak.json``
(each to a temporary file, then renamed) to ``--out``.  The exit status is 1 if any unexpected exception
occurred.  All randomness comes from ``--seed`` (numpy's ``default_rng`` for the actions, consecutive reset
seeds for the environments), so a run is repeatable.
"""

from __future__ import annotations

import argparse
import json
import resource
import shlex
import sys
import time
import traceback
import warnings
from collections import Counter
from pathlib import Path

import gymnasium as gym
import numpy as np

import snake_gym
from snake_gym.atomic_files import write_text

ACTION_RANGE = 1.5
CLIMB_NOISE = 0.3
NONFINITE_EVERY = 500
STEPS_PER_VISIT = 100
MODES = {"nominal": {}, "randomized": {"domain_randomization": True}}


def _proc_status_mb(key: str) -> float | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def rss_mb() -> float:
    """The process's resident memory now (MB; its peak where /proc is missing)."""
    now = _proc_status_mb("VmRSS")
    return now if now is not None else peak_rss_mb()


def peak_rss_mb() -> float:
    """The process's peak resident memory (MB): /proc's VmHWM, or ``ru_maxrss``."""
    peak = _proc_status_mb("VmHWM")
    if peak is not None:
        return peak
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1024.0 if sys.platform != "darwin" else peak / 2**20  # kB on Linux, bytes on macOS


def soak(mode: str, n_steps: int, seed: int) -> dict:
    """Run one mode; return its record (see the module docstring)."""
    rng = np.random.default_rng(seed)
    caught: list[warnings.WarningMessage] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        envs = {env_id: gym.make(env_id, **MODES[mode]) for env_id in snake_gym.ENV_IDS}
        next_seed = seed * 1_000_000
        ends, errors = Counter(), []
        refused = clipped_steps = resets = episodes = 0
        climbing = {}  # per env: the current episode's base action, or None for a random episode

        def start(env_id, env):
            nonlocal next_seed, resets
            env.reset(seed=next_seed)
            next_seed += 1
            resets += 1
            climbing[env_id] = (env.unwrapped.action_from_offsets(snake_gym.PAPER_RHO_A, snake_gym.PAPER_RHO_PHI)
                                if rng.integers(2) else None)

        for env_id, env in envs.items():
            start(env_id, env)
        rss = [(0, rss_mb())]
        marks = {int(n_steps * k / 10) for k in range(1, 11)}
        steps, t0 = 0, time.perf_counter()
        while steps < n_steps:
            for env_id, env in envs.items():
                for _ in range(min(STEPS_PER_VISIT, n_steps - steps)):
                    if rng.integers(NONFINITE_EVERY) == 0:
                        bad = np.array([rng.choice([np.nan, np.inf, -np.inf]), 0.0], dtype=np.float32)
                        try:
                            env.step(bad)
                        except ValueError:
                            refused += 1
                        else:
                            errors.append({"step": steps, "task": env_id, "type": "no ValueError",
                                           "message": f"the action {bad.tolist()} was accepted"})
                    base = climbing[env_id]
                    if base is None:
                        action = rng.uniform(-ACTION_RANGE, ACTION_RANGE, size=2)
                    else:
                        action = np.clip(base + rng.normal(0.0, CLIMB_NOISE, size=2), -ACTION_RANGE, ACTION_RANGE)
                    action = action.astype(np.float32)
                    try:
                        _, reward, terminated, truncated, info = env.step(action)
                        if not np.isfinite(reward):
                            raise RuntimeError(f"non-finite reward {reward}")
                    except Exception as err:  # noqa: BLE001 - the soak records anything and goes on
                        errors.append({"step": steps, "task": env_id, "type": type(err).__name__,
                                       "message": str(err), "traceback": traceback.format_exc(limit=4)})
                        terminated, truncated, info = True, False, {}
                    steps += 1
                    clipped_steps += bool(info.get("action_clipped", 0))
                    if steps in marks:
                        rss.append((steps, rss_mb()))
                    if terminated or truncated:
                        episodes += 1
                        reason = ("truncated" if truncated else "sim_unstable" if info.get("sim_unstable")
                                  else "estimator_failed" if info.get("estimator_failed")
                                  else "fell" if info.get("fell") else "error")
                        ends[reason] += 1
                        start(env_id, env)
                if steps >= n_steps:
                    break
        wall = time.perf_counter() - t0
        for env in envs.values():
            env.close()
    warned = Counter(f"{w.category.__name__}: {w.message}" for w in caught)
    return {"mode": mode, "steps": steps, "episodes_ended": episodes, "resets": resets, "ends": dict(ends),
            "steps_per_s": steps / wall, "wall_s": wall, "nonfinite_actions_refused": refused,
            "steps_with_clipped_action": clipped_steps, "rss_mb": rss, "peak_rss_mb": peak_rss_mb(),
            "warnings": dict(warned), "errors": errors}


def table(records: list[dict]) -> str:
    lines = ["| mode | steps | episodes (fell / truncated / unstable / filter failed) | resets | steps/s | "
             "RSS start -> end (MB) | peak RSS (MB) | warnings | exceptions |", "|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        e = r["ends"]
        lines.append(
            f"| {r['mode']} | {r['steps']} | {r['episodes_ended']} ({e.get('fell', 0)} / {e.get('truncated', 0)} / "
            f"{e.get('sim_unstable', 0)} / {e.get('estimator_failed', 0)}) | {r['resets']} | "
            f"{r['steps_per_s']:.0f} | {r['rss_mb'][0][1]:.0f} -> {r['rss_mb'][-1][1]:.0f} | "
            f"{r['peak_rss_mb']:.0f} | {sum(r['warnings'].values())} | {len(r['errors'])} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=100_000, help="env steps per mode (default 100000)")
    parser.add_argument("--modes", nargs="+", choices=sorted(MODES), default=list(MODES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("outputs/soak"))
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error("--steps must be positive")
    records = []
    for mode in args.modes:
        print(f"{mode}: {args.steps} steps ...", flush=True)
        records.append(soak(mode, args.steps, args.seed))
        r = records[-1]
        print(f"  {r['wall_s']:.0f} s, RSS over the run (MB): "
              + ", ".join(f"{s}: {m:.0f}" for s, m in r["rss_mb"]), flush=True)
        for message, count in r["warnings"].items():
            print(f"  warning x{count}: {message}")
        for err in r["errors"][:10]:
            print(f"  exception at step {err['step']} on {err['task']}: {err['type']}: {err['message']}")
    text = table(records)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    meta = {"command": shlex.join(["python", "probes/soak.py", *(argv if argv is not None else sys.argv[1:])]),
            "seed": args.seed, "python": sys.version.split()[0], "records": records}
    write_text(args.out / "soak.json", json.dumps(meta, indent=1))
    write_text(args.out / "soak.md", f"# Soak run\n\n`{meta['command']}`\n\n{text}\n")
    return 1 if any(r["errors"] for r in records) else 0


if __name__ == "__main__":
    sys.exit(main())
