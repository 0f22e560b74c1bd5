"""The vector environments' costs: ``SubprocVecEnv`` with 1 and 2 workers and what bounds it, the thread vector
environment's scaling over worlds, the step's three parts in it, peak memory, and PPO's wall time end to end."""

from __future__ import annotations

import json
import multiprocessing as mp
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import snake_gym
from snake_gym.benchmarking import TASK, TASK_IMPORTING
from snake_gym.benchmarking.single import paper_action, peak_rss_mb
from snake_gym.envs.snake_pole_env import STEP_PARTS
from snake_gym.training import ROOT as PROJECT


def vec_throughput(n_steps: int, repeats: int) -> dict:
    """Env steps/s of ``SubprocVecEnv`` with 1 and 2 workers under the IV-B action (auto-resets included):
    both vector envs are built first and timed alternately, ``repeats`` times each; medians."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    action = paper_action(gym.make(TASK))
    vecs = {n: SubprocVecEnv([lambda: gym.make(TASK_IMPORTING) for _ in range(n)]) for n in (1, 2)}
    rates = {n: [] for n in vecs}
    try:
        for n, vec in vecs.items():
            vec.reset()
            for _ in range(20):  # warm up: imports, first settles
                vec.step(np.tile(action, (n, 1)))
        for _ in range(repeats):
            for n, vec in vecs.items():
                actions = np.tile(action, (n, 1))
                t0 = time.perf_counter()
                for _ in range(n_steps):
                    vec.step(actions)
                rates[n].append(n * n_steps / (time.perf_counter() - t0))
    finally:
        for vec in vecs.values():
            vec.close()
    one, two = float(np.median(rates[1])), float(np.median(rates[2]))
    return {"1_worker_steps_per_s": one, "2_workers_steps_per_s": two, "2_over_1": two / one}


def _alone(queue, n_steps: int) -> None:
    """A subprocess stepping one env by itself (no inter-process traffic): its steps/s go to ``queue``."""
    env = gym.make(TASK_IMPORTING, episode_duration=1e6)
    action = paper_action(env)
    env.reset(seed=0)
    for _ in range(20):
        env.step(action)
    t0 = time.perf_counter()
    for _ in range(n_steps):
        env.step(action)
    queue.put(n_steps / (time.perf_counter() - t0))


def _echo(conn) -> None:
    while (message := conn.recv()) is not None:
        conn.send(message)


def vec_bounds(n_steps: int) -> dict:
    """What bounds SubprocVecEnv's scaling: two processes stepping an env each with no traffic between them
    (their summed steps/s against one's), and the round trip of a small array through a forkserver pipe."""
    ctx = mp.get_context("forkserver")  # SubprocVecEnv's default
    queue = ctx.Queue()
    rates = {}
    for n in (1, 2):
        procs = [ctx.Process(target=_alone, args=(queue, n_steps)) for _ in range(n)]
        for p in procs:
            p.start()
        rates[n] = sum(queue.get() for _ in procs)
        for p in procs:
            p.join()
    here, there = ctx.Pipe()
    echo = ctx.Process(target=_echo, args=(there,))
    echo.start()
    message = np.zeros(17)
    here.send(message)
    here.recv()
    t0 = time.perf_counter()
    for _ in range(1000):
        here.send(message)
        here.recv()
    round_trip_us = (time.perf_counter() - t0) / 1000 * 1e6
    here.send(None)
    echo.join()
    return {"processes_1_steps_per_s": rates[1], "processes_2_steps_per_s": rates[2],
            "processes_2_over_1": rates[2] / rates[1], "pipe_round_trip_us": round_trip_us}


#: The numbers of worlds the vector environments are measured at.
VECTOR_NS = (2, 4, 8, 16)


def _rate(step, n_worlds: int, window_s: float) -> float:
    """Steps/s of ``step()`` (``n_worlds`` env steps a call) over a window of ``window_s`` seconds."""
    t0 = time.perf_counter()
    calls = 0
    while time.perf_counter() - t0 < window_s:
        step()
        calls += 1
    return n_worlds * calls / (time.perf_counter() - t0)


def vector_scaling(window_s: float, rounds: int, ns=VECTOR_NS) -> dict:
    """Env steps/s of one env, of :class:`~snake_gym.vector.SnakePoleVectorEnv` (threads: one per core) and of
    SB3's ``SubprocVecEnv`` at each N, under the IV-B action, autoresets included.  For each N the three are
    timed in turn, ``window_s`` each, ``rounds`` times; each vector env's rate is divided by the one env's of
    the same round, and the medians are reported (the machine's speed drifts; a round's three see alike)."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from snake_gym.vector import SnakePoleVectorEnv

    env = gym.make(TASK).unwrapped
    action = paper_action(env)
    env.reset(seed=0)

    def one_step():
        _, _, term, trunc, _ = env.step(action)
        if term or trunc:
            env.reset()

    out = {}
    for n in ns:
        actions = np.tile(action, (n, 1))
        ours = SnakePoleVectorEnv(TASK, n)
        sub = SubprocVecEnv([lambda: gym.make(TASK_IMPORTING) for _ in range(n)])
        try:
            ours.reset(seed=0)
            sub.reset()
            for _ in range(20):  # warm up: imports, first settles
                ours.step(actions)
                sub.step(actions)
            rows = {"one": [], "thread": [], "subproc": []}
            for _ in range(rounds):
                rows["one"].append(_rate(one_step, 1, window_s))
                rows["thread"].append(_rate(lambda: ours.step(actions), n, window_s))
                rows["subproc"].append(_rate(lambda: sub.step(actions), n, window_s))
            one = np.array(rows["one"])
            out[str(n)] = {"threads": ours.num_threads,
                           "one_steps_per_s": float(np.median(one)),
                           "thread_steps_per_s": float(np.median(rows["thread"])),
                           "subproc_steps_per_s": float(np.median(rows["subproc"])),
                           "thread_over_one": float(np.median(np.array(rows["thread"]) / one)),
                           "subproc_over_one": float(np.median(np.array(rows["subproc"]) / one)),
                           "thread_over_subproc": float(np.median(np.array(rows["thread"])
                                                                  / np.array(rows["subproc"])))}
        finally:
            ours.close()
            sub.close()
    return out


def batched_end_gain(window_s: float, rounds: int, ns=(8, 16, 32)) -> dict:
    """For each N, a thread vector env's steps/s with its worlds' steps ending together (the filters stacked:
    :attr:`~snake_gym.vector.SnakePoleVectorEnv.batched_end` True) against each world's ending as its physics
    ends (False): the two timed in turn in the same vector env, ``window_s`` each, ``rounds`` times, the order
    swapped every round; the median ratio and its quartiles over the rounds (what
    :data:`~snake_gym.vector.BATCHED_END_FROM` is chosen on)."""
    from snake_gym.vector import BATCHED_END_FROM, SnakePoleVectorEnv

    out = {"default_from": BATCHED_END_FROM}
    for n in ns:
        vec = SnakePoleVectorEnv(TASK, n)
        try:
            vec.reset(seed=0)
            action = paper_action(vec.unwrapped_envs[0])
            actions = np.tile(action, (n, 1))
            for _ in range(20):
                vec.step(actions)
            rates = {True: [], False: []}
            for k in range(rounds):
                for together in ((True, False) if k % 2 == 0 else (False, True)):
                    vec.batched_end = together
                    rates[together].append(_rate(lambda: vec.step(actions), n, window_s))
        finally:
            vec.close()
        ratio = np.array(rates[True]) / np.array(rates[False])
        out[str(n)] = {"together_steps_per_s": float(np.median(rates[True])),
                       "apart_steps_per_s": float(np.median(rates[False])),
                       "together_over_apart": float(np.median(ratio)),
                       "quartiles": [float(q) for q in np.percentile(ratio, [25, 75])]}
    return out


def vector_profile(n_steps: int, ns=(2, 8, 16)) -> dict:
    """What a world's step costs in its three parts (us: the Python before the physics, the physics, the Python
    after it), alone (one env stepping by itself) and in a vector env of N worlds (where the physics of one
    world runs beside another's Python), and the speed-ups those parts allow on this machine's cores.

    With N = 2 the two worlds' Python after the physics cannot overlap each other (the GIL) and neither can
    start before its physics ends, so a step takes at least ``2 begin + physics + 2 end``; with many worlds on
    ``c`` cores, at best ``(begin + physics + end) / c`` a world.  The bounds use the parts measured in the
    vector env; one env takes ``begin + physics + end`` alone."""
    from snake_gym.vector import SnakePoleVectorEnv, available_cores

    cores = available_cores()
    action = None
    alone = dict.fromkeys(STEP_PARTS, 0.0)
    env = gym.make(TASK, episode_duration=1e6).unwrapped
    env.reset(seed=0)
    action = paper_action(env)
    for _ in range(20):
        env.step(action)
    env.part_times = alone  # the step's parts time themselves (SnakePoleEnv.part_times)
    for _ in range(n_steps):
        env.step(action)
    alone = {k: 1e6 * v / n_steps for k, v in alone.items()}
    one = sum(alone.values())
    out = {"cores": cores, "alone_us": alone}
    for n in ns:
        vec = SnakePoleVectorEnv(TASK, n, episode_duration=1e6)
        try:
            vec.reset(seed=0)
            actions = np.tile(action, (n, 1))
            for _ in range(20):
                vec.step(actions)
            for world in vec.unwrapped_envs:
                world.part_times = dict.fromkeys(STEP_PARTS, 0.0)
            steps = max(n_steps // n, 10)
            for _ in range(steps):
                vec.step(actions)
        finally:
            vec.close()
        parts = {k: 1e6 * sum(w.part_times[k] for w in vec.unwrapped_envs) / (steps * n) for k in STEP_PARTS}
        b, p, e = parts["begin"], parts["physics"], parts["end"]
        bound = (one / ((2 * b + p + 2 * e) / 2) if n == 2 else one / ((b + p + e) / min(cores, n)))
        out[str(n)] = {"parts_us": parts, "bound_over_one": bound, "batched_end": vec.batched_end}
    return out


def ppo_wall(steps: int) -> dict:
    """Wall time (s) of ``scripts/train.py`` training PPO for ``steps`` steps on the task (its ``ppo.yml`` entry:
    2 envs), end to end in a fresh process, with ``SubprocVecEnv`` (the default before the thread vector env)
    and with the thread vector env (the default now); the same seed, so the same training."""
    import tempfile

    out = {}
    train = PROJECT / "scripts" / "train.py"
    with tempfile.TemporaryDirectory(prefix="snake_gym_bench_") as folder:
        for kind in ("subproc", "thread"):
            t0 = time.perf_counter()
            done = subprocess.run([sys.executable, str(train), "--algo", "ppo", "--env", TASK, "--steps", str(steps),
                                   "--vec-env", kind, "--run", str(Path(folder) / kind)],
                                  capture_output=True, text=True)
            if done.returncode:
                raise RuntimeError(f"scripts/train.py --vec-env {kind} failed:\n{done.stderr[-3000:]}")
            out[f"{kind}_s"] = time.perf_counter() - t0
    out["steps"] = steps
    out["thread_speedup"] = out["subproc_s"] / out["thread_s"]
    return out


def child_memory(kind: str) -> None:
    """Run in a fresh interpreter: one env, a 2-worker SubprocVecEnv, or a thread vector env of N worlds
    (``"thread:N"``, on the task, or ``"family:N"``, on ``PoleFamily-v1`` after 40 resets a world, which fill
    each world's cache of built worlds), for 200 steps; print peak RSS (MB)."""
    if kind.startswith(("thread:", "family:")):
        from snake_gym.vector import SnakePoleVectorEnv

        name, n = kind.split(":")
        n = int(n)
        vec = SnakePoleVectorEnv(TASK if name == "thread" else snake_gym.FAMILY_ID, n)
        vec.reset(seed=0)
        actions = np.tile(paper_action(vec.unwrapped_envs[0]), (n, 1))
        for _ in range(40 if name == "family" else 0):
            vec.reset()
        for _ in range(200):
            vec.step(actions)
        vec.close()
        print(json.dumps({"total_mb": peak_rss_mb()}))
        return
    if kind == "one":
        env = gym.make(TASK)
        env.reset(seed=0)
        action = paper_action(env)
        for _ in range(200):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()
        print(json.dumps({"total_mb": peak_rss_mb()}))
        return
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = SubprocVecEnv([lambda: gym.make(TASK_IMPORTING) for _ in range(2)])
    action = np.tile(paper_action(gym.make(TASK)), (2, 1))
    vec.reset()
    for _ in range(200):
        vec.step(action)
    workers = [peak_rss_mb(p.pid) for p in vec.processes]
    main = peak_rss_mb()
    vec.close()
    print(json.dumps({"main_mb": main, "workers_mb": workers, "total_mb": main + sum(workers)}))


def memory(kind: str) -> dict:
    """:func:`child_memory`'s figures for ``kind``, measured in a fresh interpreter."""
    out = subprocess.run([sys.executable, "-c", f"from {__name__} import child_memory; child_memory({kind!r})"],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])
