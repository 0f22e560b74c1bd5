"""Benchmark: what a simulated step costs, from raw MuJoCo to vectorised environments, in one run.

    python scripts/benchmark.py [--seconds 20] [--repeats 5] [--out outputs/benchmark] [--pipe-only]

Prints one Markdown table and writes it, with the same figures as JSON, to ``--out`` (``benchmark.md``,
``benchmark.json``).  On the default task (``SnakeGym/PoleClimb-v1``: the default robot wrapped on a 10 cm
pole) it measures:

* raw ``mujoco.mj_step`` replaying the exact command stream of the paper's IV-B constant action from the
  exact state after reset: physics steps/s and real-time factor (what MuJoCo alone costs);
* ``env.step`` under that action, unwrapped and through ``gym.make``'s wrappers: real-time factor and its
  time as a ratio to the raw replay (the Python, EKF and reward overhead); the two are timed alternately,
  ``--repeats`` times each, and the medians compared;
* ``reset``: the first at a start phase (it settles the robot, 1 s of physics), a later one (the settled
  state restored), and one of a randomised world (rebuilt and settled afresh);
* a reset of the family (``SnakeGym/PoleFamily-v0``), over its first 100 draws and again once their
  placements are remembered, as a share of a mean episode's stepping time (:func:`family_reset`);
* steps/s under a uniformly random policy, its resets included, against the constant action's;
* one EKF step (us, and as a share of ``env.step``);
* Gymnasium's ``Ant-v5`` under a random policy, as a reference (needs ``pip install 'snake_gym[bench]'``);
* ``SubprocVecEnv`` throughput with 1 and 2 workers, and what bounds it: two processes stepping an env each
  with no traffic between them, and the round trip of a small message through a pipe;
* peak memory (RSS) of a process running one environment, and of one running a 2-worker vector env (its
  own and its workers' peaks, summed: shared pages count once per process);
* MuJoCo's own per-stage timers (``data.timer``) per physics step during the raw replay;
* inside a pipe (``SnakeGym/PipeClimb-v0``: a 26 cm bore of 24 box staves) against the pole, each under the
  IV-B action: raw ``mj_step``, its collision stage, the contacts, and ``env.step`` (:func:`pipe_against_pole`).

Environments start from placement phase 0 with seed 0 unless a row says otherwise; the settle cache is warmed
before timing (a training run pays its 12 settles once).  The load average is printed before and after: the
figures are only comparable within a run and on an idle machine.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import snake_gym
from snake_gym.atomic_files import write_text
from snake_gym.provenance import describe, stack
from snake_gym.envs import DomainRandomization
from snake_gym.estimation.ekf import GaitEKF

TASK = "SnakeGym/PoleClimb-v1"
#: The same id, importing the package first (subprocess workers start without it).
TASK_IMPORTING = f"snake_gym:{TASK}"
#: The speed issue's acceptance figures, checked in the table's last column.
GOALS = {"env_rtf": 35.0, "env_over_raw": 1.15, "reset_ms": 5.0, "random_over_constant": 0.70,
         "vec2_over_vec1": 1.70, "family_reset_share": 0.10,
         # the thread vector env's issue: over one env at N = 2 and 8, over SubprocVecEnv at equal N, memory a
         # world, and a 100k-step PPO training end to end against SubprocVecEnv's
         "thread_2_over_one": 1.6, "thread_8_over_one": 1.8, "thread_over_subproc": 1.3, "mb_per_world": 20.0,
         "ppo_speedup": 1.3,
         # the pipe's issue: a pipe task's env.step against the pole task's
         "pipe_over_pole": 1.5}
#: The pipe task timed against :data:`TASK`.
PIPE_TASK = "SnakeGym/PipeClimb-v0"


def paper_action(env) -> np.ndarray:
    """The paper's IV-B constant action (curvature + position compliance)."""
    return env.unwrapped.action_from_offsets(snake_gym.PAPER_RHO_A, snake_gym.PAPER_RHO_PHI)


def peak_rss_mb(pid: int | str = "self") -> float:
    """A process's peak resident set size (MB), from Linux's ``/proc/<pid>/status`` (NaN elsewhere)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float("nan")


# ------------------------------------------------------------------------------------------- single env
def record_constant(env, n_steps: int):
    """Reset, then run the IV-B action; returns (state after reset, per-step ctrl, per-step joint angles with
    encoder-like noise from a generator of its own, so that the episode's own noise is untouched)."""
    u = env.unwrapped
    env.reset(seed=0, options={"start_phase": 0.0})
    m, d = u.model, u.data
    state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    action = paper_action(env)
    ctrls, thetas = np.empty((n_steps, m.nu)), np.empty((n_steps, u.sim.gait.n_joints))
    noise = np.random.default_rng(0)
    for k in range(n_steps):
        env.step(action)
        ctrls[k] = d.ctrl
        thetas[k] = u.sim.truth().joint_angles_rad + 0.01 * noise.standard_normal(thetas.shape[1])
    return state, ctrls, thetas


def time_env(env, n_steps: int) -> float:
    """Wall seconds of ``n_steps`` IV-B steps after a reset at phase 0 (the reset not counted)."""
    action = paper_action(env)
    env.reset(seed=0, options={"start_phase": 0.0})
    t0 = time.perf_counter()
    for _ in range(n_steps):
        env.step(action)
    return time.perf_counter() - t0


def time_raw(env, state, ctrls, zero_timers: bool = False) -> float:
    """Wall seconds of replaying ``ctrls`` with bare ``mj_step`` from ``state`` (each held one control period)."""
    u = env.unwrapped
    m, d, nsub = u.model, u.data, u.sim.config.n_substeps
    mujoco.mj_resetData(m, d)
    mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(m, d)
    if zero_timers:
        for t in d.timer:
            t.duration, t.number = 0.0, 0
    t0 = time.perf_counter()
    for c in ctrls:
        d.ctrl[:] = c
        mujoco.mj_step(m, d, nstep=nsub)
    return time.perf_counter() - t0


def time_reset(make, repeats: int) -> dict:
    first = []
    for k in range(repeats):  # a new env each time: placements are remembered across envs, settles are not
        env = make()
        t0 = time.perf_counter()
        env.reset(seed=k, options={"start_phase": 0.0})
        first.append(time.perf_counter() - t0)
    cached = []
    for k in range(max(repeats, 20)):
        t0 = time.perf_counter()
        env.reset(seed=k, options={"start_phase": 0.0})
        cached.append(time.perf_counter() - t0)
    drawn = make(domain_randomization=DomainRandomization())
    drawn.reset(seed=0)
    randomised = []
    for k in range(repeats):
        t0 = time.perf_counter()
        drawn.reset(seed=k + 1)
        randomised.append(time.perf_counter() - t0)
    return {"first_at_phase_ms": 1e3 * float(np.median(first)), "cached_ms": 1e3 * float(np.median(cached)),
            "randomised_ms": 1e3 * float(np.median(randomised))}


def pipe_against_pole(seconds: float, repeats: int) -> dict:
    """A pipe task's step against the pole task's, each under the IV-B action from the state after reset at
    phase 0: raw ``mj_step`` replaying the recorded commands (us a physics step, and MuJoCo's collision timer
    in it), the mean number of contacts, and ``env.step`` (us); medians of ``repeats``."""
    out = {}
    for name, env_id in (("pole", TASK), ("pipe", PIPE_TASK)):
        env = gym.make(env_id)
        u = env.unwrapped
        n_steps = max(int(round(seconds / u.dt)), 1)
        state, ctrls, _ = record_constant(env, n_steps)
        raw, stepped, contacts = [], [], []
        for _ in range(repeats):
            raw.append(time_raw(env, state, ctrls, zero_timers=True))
            stepped.append(time_env(env, n_steps))
        time_raw(env, state, ctrls, zero_timers=True)
        timer = u.data.timer[mujoco.mjtTimer.mjTIMER_POS_COLLISION]  # a live view: read it now, before reset
        collision_us = 1e6 * timer.duration / max(timer.number, 1)
        env.reset(seed=0, options={"start_phase": 0.0})
        action = paper_action(env)
        for _ in range(n_steps):
            env.step(action)
            contacts.append(u.data.ncon)
        n_physics = n_steps * u.sim.config.n_substeps
        out[name] = {"env_id": env_id, "raw_us_per_physics_step": 1e6 * float(np.median(raw)) / n_physics,
                     "collision_us_per_physics_step": collision_us,
                     "mean_contacts": float(np.mean(contacts)), "env_step_us": 1e6 * float(np.median(stepped)) / n_steps,
                     "geoms": int(u.model.ngeom)}
        env.close()
    out["env_step_ratio"] = out["pipe"]["env_step_us"] / out["pole"]["env_step_us"]
    out["raw_ratio"] = out["pipe"]["raw_us_per_physics_step"] / out["pole"]["raw_us_per_physics_step"]
    return out


def family_reset(n_resets: int, n_episodes: int) -> dict:
    """What a reset of ``SnakeGym/PoleFamily-v0`` costs against a mean episode's stepping.

    ``n_resets`` resets with seeds 0, 1, ... on a fresh environment (cold: each new diameter and phase solves
    its placement, each new world is built and settled), then the same seeds again (warm: the placements are
    remembered, the worlds, drawn anew each time, are rebuilt and settled; this is a long training run's steady
    state).  The stepping time of a mean episode is the mean drawn duration in periods times the time of one
    ``env.step`` in the family, measured over ``n_episodes`` whole episodes under the paper's IV-B action."""
    env = gym.make(snake_gym.FAMILY_ID)
    u = env.unwrapped
    cold, warm, durations = [], [], []
    for times in (cold, warm):
        for k in range(n_resets):
            t0 = time.perf_counter()
            _, info = env.reset(seed=k)
            times.append(time.perf_counter() - t0)
            durations.append(info["context"].duration_s)
    steps, stepping = 0, 0.0
    for k in range(n_episodes):
        env.reset(seed=k)
        action = paper_action(env)
        t0 = time.perf_counter()
        while True:
            _, _, terminated, truncated, _ = env.step(action)
            steps += 1
            if terminated or truncated:
                break
        stepping += time.perf_counter() - t0
    step_s = stepping / steps
    episode_s = float(np.mean(durations)) / u.control_dt * step_s
    return {"resets": n_resets, "episodes_stepped": n_episodes, "cold_mean_ms": 1e3 * float(np.mean(cold)),
            "warm_mean_ms": 1e3 * float(np.mean(warm)), "warm_median_ms": 1e3 * float(np.median(warm)),
            "mean_duration_s": float(np.mean(durations)), "us_per_step": 1e6 * step_s,
            "mean_episode_stepping_s": episode_s, "warm_share": float(np.mean(warm)) / episode_s,
            "cold_share": float(np.mean(cold)) / episode_s}


def random_policy(make, n_steps: int, repeats: int) -> dict:
    """Steps/s of uniformly random actions, resets included, after warming the settle cache."""
    env = make()
    for k in range(env.unwrapped.n_start_phases):
        env.reset(seed=k, options={"start_phase": k * np.pi / env.unwrapped.n_start_phases})
    rates, episodes = [], []
    for r in range(repeats):
        env.action_space.seed(r)
        env.reset(seed=r)
        n_episodes = 1
        t0 = time.perf_counter()
        for _ in range(n_steps):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()
                n_episodes += 1
        rates.append(n_steps / (time.perf_counter() - t0))
        episodes.append(n_steps / n_episodes)
    return {"steps_per_s": float(np.median(rates)), "mean_episode_steps": float(np.mean(episodes))}


def ant_reference(n_steps: int, repeats: int) -> dict | None:
    try:
        env = gym.make("Ant-v5")
    except (gym.error.Error, ImportError) as err:
        return {"error": f"{type(err).__name__}: {err}"}
    rates = []
    for r in range(repeats):
        env.reset(seed=r)
        env.action_space.seed(r)
        t0 = time.perf_counter()
        for _ in range(n_steps):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()
        rates.append(n_steps / (time.perf_counter() - t0))
    rate = float(np.median(rates))
    return {"steps_per_s": rate, "real_time_factor": rate * env.unwrapped.dt, "dt_s": env.unwrapped.dt}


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


# ------------------------------------------------------------------------------------------- vector envs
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


def _timed_parts(env, times: dict) -> None:
    """Make ``env`` (a SnakePoleEnv) add the seconds of its step's three parts to ``times``."""
    def timed(name, fn):
        def call(*args):
            t0 = time.perf_counter()
            result = fn(*args)
            times[name] += time.perf_counter() - t0
            return result
        return call

    env._begin_step = timed("begin", env._begin_step)
    env._end_step = timed("end", env._end_step)
    sim_physics = env.sim.physics
    env.sim.physics = timed("physics", sim_physics)


def vector_profile(n_steps: int, ns=(2, 8)) -> dict:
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
    alone = dict.fromkeys(("begin", "physics", "end"), 0.0)
    env = gym.make(TASK, episode_duration=1e6).unwrapped
    env.reset(seed=0)
    action = paper_action(env)
    for _ in range(20):
        env.step(action)
    _timed_parts(env, alone)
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
            parts = dict.fromkeys(("begin", "physics", "end"), 0.0)
            for world in vec.unwrapped_envs:
                _timed_parts(world, parts)
            steps = max(n_steps // n, 10)
            for _ in range(steps):
                vec.step(actions)
        finally:
            vec.close()
        parts = {k: 1e6 * v / (steps * n) for k, v in parts.items()}
        b, p, e = parts["begin"], parts["physics"], parts["end"]
        bound = (one / ((2 * b + p + 2 * e) / 2) if n == 2 else one / ((b + p + e) / min(cores, n)))
        out[str(n)] = {"parts_us": parts, "bound_over_one": bound}
    return out


def ppo_wall(steps: int) -> dict:
    """Wall time (s) of ``scripts/train.py`` training PPO for ``steps`` steps on the task (its ``ppo.yml`` entry:
    2 envs), end to end in a fresh process, with ``SubprocVecEnv`` (the default before the thread vector env)
    and with the thread vector env (the default now); the same seed, so the same training."""
    import tempfile

    out = {}
    train = Path(__file__).resolve().parent / "train.py"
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


# ------------------------------------------------------------------------------------------- memory (children)
def child_memory(kind: str) -> None:
    """Run in a fresh interpreter: one env, a 2-worker SubprocVecEnv, or a thread vector env of N worlds
    (``"thread:N"``, on the task, or ``"family:N"``, on ``PoleFamily-v0`` after 40 resets a world, which fill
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
    out = subprocess.run([sys.executable, __file__, "--child-memory", kind], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


# ------------------------------------------------------------------------------------------- main
def run(seconds: float, repeats: int, vector_window_s: float = 1.0, vector_rounds: int = 5,
        ppo_steps: int = 100_000, vector_ns=VECTOR_NS, memory_worlds: int = 16) -> dict:
    load_before = os.getloadavg()
    wall0 = time.perf_counter()
    make = lambda **kw: gym.make(TASK, episode_duration=seconds + 1.0, **kw)  # noqa: E731
    env = make()
    u = env.unwrapped
    n_steps = int(round(seconds / u.dt))
    physics_dt = u.sim.config.physics_dt_s
    n_physics = n_steps * u.sim.config.n_substeps
    state, ctrls, thetas = record_constant(env, n_steps)

    raw, unwrapped, wrapped = [], [], []
    for _ in range(repeats):  # alternate, so that a change of load hits all three alike
        raw.append(time_raw(env, state, ctrls))
        unwrapped.append(time_env(u, n_steps))
        wrapped.append(time_env(env, n_steps))
    time_raw(env, state, ctrls, zero_timers=True)
    d = u.data
    stages = {}
    for i, t in enumerate(d.timer):
        if t.number:
            stages[mujoco.mjtTimer(i).name.removeprefix("mjTIMER_").lower()] = t.duration / t.number * 1e6
    raw_s, unwrapped_s, wrapped_s = (float(np.median(x)) for x in (raw, unwrapped, wrapped))

    # The same env reset at phase 0 replays the recorded command stream: the EKF on its encoder readings.
    ekf = GaitEKF.from_encoder_std(u.sim.gait, 0.01)
    ekf_times = []
    for _ in range(repeats):
        ekf.reset(u.sim.placement.alpha, np.zeros(3))
        t0 = time.perf_counter()
        for theta in thetas:
            ekf.step(theta, u.dt)
        ekf_times.append((time.perf_counter() - t0) / n_steps)
    ekf_us = 1e6 * float(np.median(ekf_times))

    constant_rate = n_steps / wrapped_s
    results = {
        "machine": {"cpu_count": os.cpu_count(), "processor": _cpu_model(), "python": platform.python_version(),
                    "mujoco": mujoco.__version__, "gymnasium": gym.__version__, "numpy": np.__version__,
                    "load_average_before": load_before[0]},
        "setup": {"task": TASK, "physics_dt_s": physics_dt, "control_dt_s": u.dt, "simulated_s": seconds,
                  "steps": n_steps, "repeats": repeats,
                  "pole_primitive": u.sim.config.pole_primitive},
        "raw_mj_step": {"physics_steps_per_s": n_physics / raw_s, "real_time_factor": seconds / raw_s,
                        "us_per_physics_step": 1e6 * raw_s / n_physics},
        "env_step_unwrapped": {"real_time_factor": seconds / unwrapped_s, "over_raw": unwrapped_s / raw_s,
                               "us_per_step": 1e6 * unwrapped_s / n_steps},
        "env_step": {"real_time_factor": seconds / wrapped_s, "over_raw": wrapped_s / raw_s,
                     "steps_per_s": constant_rate, "us_per_step": 1e6 * wrapped_s / n_steps},
        "ekf_step": {"us": ekf_us, "share_of_env_step": ekf_us / (1e6 * wrapped_s / n_steps)},
        "reset": time_reset(make, repeats),
        "family_reset": family_reset(100, 10),
        "mujoco_timers_us_per_physics_step": stages,
        "pipe_against_pole": pipe_against_pole(seconds, repeats),
    }
    rnd = random_policy(lambda: gym.make(TASK), 5 * n_steps, repeats)
    results["random_policy"] = {**rnd, "over_constant": rnd["steps_per_s"] / constant_rate}
    results["ant_v5"] = ant_reference(5 * n_steps, repeats)
    results["subproc_vec_env"] = {**vec_throughput(n_steps, repeats), **vec_bounds(n_steps)}
    results["peak_rss_mb"] = {"one_env": memory("one")["total_mb"], "vec_env_2_workers": memory("vec")}
    if vector_rounds:
        results["vector"] = {"scaling": vector_scaling(vector_window_s, vector_rounds, vector_ns),
                             "profile": vector_profile(max(n_steps, 100))}
        m = memory_worlds
        mem = {f"{name}_{n}": memory(f"{name}:{n}")["total_mb"] for name in ("thread", "family") for n in (1, m)}
        results["vector"]["memory_mb"] = {
            **mem, "worlds": m, "thread_per_added_world": (mem[f"thread_{m}"] - mem["thread_1"]) / (m - 1),
            "family_per_added_world": (mem[f"family_{m}"] - mem["family_1"]) / (m - 1)}
    if ppo_steps:
        results["ppo_training"] = ppo_wall(ppo_steps)
    results["machine"]["load_average_after"] = os.getloadavg()[0]
    results["wall_s"] = time.perf_counter() - wall0
    return results


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def vector_rows(v: dict, goal) -> list[tuple[str, str, str]]:
    """The table's rows for the vector environments (:func:`vector_scaling`, :func:`vector_profile`, memory)."""
    rows = []
    for n, x in v["scaling"].items():
        target = GOALS.get(f"thread_{n}_over_one")
        text = f">= {GOALS['thread_over_subproc']}x `SubprocVecEnv`"
        ok = x["thread_over_subproc"] >= GOALS["thread_over_subproc"]
        if target is not None:
            text = f">= {target}x one env, " + text
            ok = ok and x["thread_over_one"] >= target
        rows.append((f"thread vector env, {n} worlds ({x['threads']} threads)",
                     f"{x['thread_steps_per_s']:.0f} steps/s, {x['thread_over_one']:.2f}x one env; "
                     f"`SubprocVecEnv` {x['subproc_steps_per_s']:.0f} steps/s, {x['subproc_over_one']:.2f}x; "
                     f"threads {x['thread_over_subproc']:.2f}x `SubprocVecEnv`", goal(ok, text)))
    prof = v["profile"]

    def parts(p):
        return f"{p['begin']:.0f} + {p['physics']:.0f} + {p['end']:.0f} us"

    rows.append(("a world's step: Python before + physics + Python after, one env alone", parts(prof["alone_us"]),
                 ""))
    for n in ("2", "8"):
        if n in prof:
            rows.append((f"the same in a {n}-world thread vector env", f"{parts(prof[n]['parts_us'])}: at best "
                         f"{prof[n]['bound_over_one']:.2f}x one env on {prof['cores']} cores", ""))
    mem = v["memory_mb"]
    m = mem["worlds"]
    rows.append((f"peak RSS, thread vector env, 1 and {m} worlds", f"{mem['thread_1']:.0f} and "
                 f"{mem[f'thread_{m}']:.0f} MB: {mem['thread_per_added_world']:.1f} MB a world",
                 goal(mem["thread_per_added_world"] <= GOALS["mb_per_world"], f"<= {GOALS['mb_per_world']:g} MB")))
    rows.append(("the same on the family, 40 resets a world (caches of 32 built worlds full)",
                 f"{mem['family_1']:.0f} and {mem[f'family_{m}']:.0f} MB: {mem['family_per_added_world']:.1f} MB a "
                 "world", goal(mem["family_per_added_world"] <= GOALS["mb_per_world"],
                               f"<= {GOALS['mb_per_world']:g} MB")))
    return rows


def markdown(r: dict) -> str:
    def goal(ok: bool, text: str) -> str:
        return f"{'met' if ok else 'NOT met'} ({text})"

    s, raw, env, reset, rnd = r["setup"], r["raw_mj_step"], r["env_step"], r["reset"], r["random_policy"]
    vec, mem, ant = r["subproc_vec_env"], r["peak_rss_mb"], r["ant_v5"]
    rows = [
        ("raw `mj_step`, same state and commands", f"{raw['physics_steps_per_s']:.0f} physics steps/s, "
         f"{raw['real_time_factor']:.1f}x real time ({raw['us_per_physics_step']:.1f} us a step)", ""),
        ("`env.step`, unwrapped", f"{r['env_step_unwrapped']['real_time_factor']:.1f}x real time, "
         f"{r['env_step_unwrapped']['over_raw']:.3f}x raw", ""),
        ("`env.step` through `gym.make`", f"{env['real_time_factor']:.1f}x real time, {env['steps_per_s']:.0f} "
         f"steps/s, {env['over_raw']:.3f}x raw",
         goal(env["real_time_factor"] >= GOALS["env_rtf"] and env["over_raw"] <= GOALS["env_over_raw"],
              f">= {GOALS['env_rtf']:g}x, <= {GOALS['env_over_raw']}x raw")),
        ("one EKF step", f"{r['ekf_step']['us']:.0f} us, {100 * r['ekf_step']['share_of_env_step']:.1f} % of "
         "`env.step`", ""),
        ("`reset`, settled state restored", f"{reset['cached_ms']:.2f} ms",
         goal(reset["cached_ms"] < GOALS["reset_ms"], f"< {GOALS['reset_ms']:g} ms")),
        ("`reset`, first at a phase (settles)", f"{reset['first_at_phase_ms']:.1f} ms", ""),
        ("`reset`, randomised world (rebuilt, settles)", f"{reset['randomised_ms']:.1f} ms", ""),
        ("`reset`, the family (`PoleFamily-v0`), placements remembered",
         f"{r['family_reset']['warm_mean_ms']:.1f} ms mean ({r['family_reset']['warm_median_ms']:.1f} median), "
         f"{100 * r['family_reset']['warm_share']:.1f} % of a mean episode's stepping "
         f"({r['family_reset']['mean_episode_stepping_s']:.2f} s: {r['family_reset']['mean_duration_s']:.1f} s "
         f"at {r['family_reset']['us_per_step']:.0f} us a step)",
         goal(r["family_reset"]["warm_share"] <= GOALS["family_reset_share"],
              f"<= {100 * GOALS['family_reset_share']:g} %")),
        ("`reset`, the family, first 100 (placements solved)",
         f"{r['family_reset']['cold_mean_ms']:.1f} ms mean, {100 * r['family_reset']['cold_share']:.1f} %", ""),
        ("random policy, resets included", f"{rnd['steps_per_s']:.0f} steps/s ({rnd['mean_episode_steps']:.1f} "
         f"steps an episode), {rnd['over_constant']:.2f}x the constant action",
         goal(rnd["over_constant"] >= GOALS["random_over_constant"], f">= {GOALS['random_over_constant']}x")),
        ("`SubprocVecEnv`, 1 worker", f"{vec['1_worker_steps_per_s']:.0f} steps/s", ""),
        ("`SubprocVecEnv`, 2 workers", f"{vec['2_workers_steps_per_s']:.0f} steps/s, {vec['2_over_1']:.2f}x one",
         goal(vec["2_over_1"] >= GOALS["vec2_over_vec1"], f">= {GOALS['vec2_over_vec1']}x")),
        ("bound: 2 processes, an env each, no traffic", f"{vec['processes_2_steps_per_s']:.0f} steps/s, "
         f"{vec['processes_2_over_1']:.2f}x one process ({vec['processes_1_steps_per_s']:.0f})", ""),
        ("bound: pipe round trip (forkserver, 17 floats)", f"{vec['pipe_round_trip_us']:.0f} us", ""),
        ("peak RSS, one env", f"{mem['one_env']:.0f} MB", ""),
        ("peak RSS, 2-worker vector env", f"{mem['vec_env_2_workers']['total_mb']:.0f} MB (main "
         f"{mem['vec_env_2_workers']['main_mb']:.0f} + workers "
         f"{' + '.join(f'{w:.0f}' for w in mem['vec_env_2_workers']['workers_mb'])})", ""),
    ]
    pp = r["pipe_against_pole"]
    for name in ("pole", "pipe"):
        x = pp[name]
        rows.append((f"`{x['env_id']}`: raw `mj_step`, collision, contacts, `env.step`",
                     f"{x['raw_us_per_physics_step']:.1f} us a physics step ({x['collision_us_per_physics_step']:.1f} "
                     f"in collision; {x['geoms']} geoms, {x['mean_contacts']:.1f} contacts), {x['env_step_us']:.0f} "
                     "us an `env.step`", ""))
    rows.append(("inside a pipe against the pole", f"`env.step` {pp['env_step_ratio']:.2f}x, raw `mj_step` "
                 f"{pp['raw_ratio']:.2f}x", goal(pp["env_step_ratio"] <= GOALS["pipe_over_pole"],
                                                  f"<= {GOALS['pipe_over_pole']}x the pole's")))
    if "vector" in r:
        rows += vector_rows(r["vector"], goal)
    if "ppo_training" in r:
        ppo = r["ppo_training"]
        rows.append((f"PPO, {ppo['steps']} steps end to end (`scripts/train.py`, 2 envs)",
                     f"{ppo['subproc_s']:.0f} s with `SubprocVecEnv`, {ppo['thread_s']:.0f} s with threads: "
                     f"{ppo['thread_speedup']:.2f}x", goal(ppo["thread_speedup"] >= GOALS["ppo_speedup"],
                                                          f">= {GOALS['ppo_speedup']}x")))
    if "error" in ant:
        rows.append(("Gymnasium `Ant-v5`, random policy", f"not measured: {ant['error']}", ""))
    else:
        rows.append(("Gymnasium `Ant-v5`, random policy", f"{ant['steps_per_s']:.0f} steps/s, "
                     f"{ant['real_time_factor']:.0f}x real time", ""))
    m = r["machine"]
    lines = [f"`{s['task']}`, physics step {s['physics_dt_s'] * 1000:g} ms ({s['pole_primitive']} pole), control "
             f"period {s['control_dt_s'] * 1000:g} ms, {s['simulated_s']:g} s simulated x {s['repeats']} repeats; "
             f"{m['cpu_count']} cores ({m['processor']}), load average {m['load_average_before']:.2f} before, "
             f"{m['load_average_after']:.2f} after; MuJoCo {m['mujoco']}, {r['wall_s']:.0f} s in all.", "",
             "| what | measured | goal |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    lines += ["", "MuJoCo's timers, per physics step during the raw replay (us):", "",
              "| " + " | ".join(r["mujoco_timers_us_per_physics_step"]) + " |",
              "|" + "---|" * len(r["mujoco_timers_us_per_physics_step"]),
              "| " + " | ".join(f"{v:.2f}" for v in r["mujoco_timers_us_per_physics_step"].values()) + " |"]
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per timed run")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per figure (medians reported)")
    parser.add_argument("--out", default="outputs/benchmark", help="folder for benchmark.md and benchmark.json")
    parser.add_argument("--vector-window", type=float, default=1.0,
                        help="seconds each vector env is timed for in a round (default 1)")
    parser.add_argument("--vector-rounds", type=int, default=5,
                        help="rounds of the vector envs' timing, medians reported (0 skips the vector rows)")
    parser.add_argument("--vector-ns", type=int, nargs="+", default=list(VECTOR_NS), metavar="N",
                        help=f"numbers of worlds the vector envs are timed at (default {' '.join(map(str, VECTOR_NS))})")
    parser.add_argument("--memory-worlds", type=int, default=16,
                        help="worlds of the vector env whose memory is measured against one (default 16)")
    parser.add_argument("--ppo-steps", type=int, default=100_000,
                        help="steps of the PPO training timed with each vector env (0 skips it)")
    parser.add_argument("--child-memory", help=argparse.SUPPRESS)
    parser.add_argument("--pipe-only", action="store_true",
                        help="measure only the pipe task against the pole task, and print that (nothing written)")
    args = parser.parse_args(argv)
    if args.child_memory:
        child_memory(args.child_memory)
        return
    if args.pipe_only:
        load = os.getloadavg()[0]
        pp = pipe_against_pole(args.seconds, args.repeats)
        for name in ("pole", "pipe"):
            x = pp[name]
            print(f"{x['env_id']}: raw mj_step {x['raw_us_per_physics_step']:.1f} us a physics step "
                  f"({x['collision_us_per_physics_step']:.1f} in collision; {x['geoms']} geoms, "
                  f"{x['mean_contacts']:.1f} contacts), env.step {x['env_step_us']:.0f} us")
        print(f"pipe against pole: env.step {pp['env_step_ratio']:.2f}x, raw mj_step {pp['raw_ratio']:.2f}x (goal "
              f"<= {GOALS['pipe_over_pole']}x); load average {load:.2f} before, {os.getloadavg()[0]:.2f} after; "
              f"{describe(stack())}")
        return
    if args.seconds <= 0 or args.repeats < 1:
        parser.error("--seconds must be positive and --repeats at least 1")
    if args.vector_window <= 0 or args.vector_rounds < 0 or args.ppo_steps < 0:
        parser.error("--vector-window must be positive, --vector-rounds and --ppo-steps at least 0")
    if min(args.vector_ns) < 1 or args.memory_worlds < 2:
        parser.error("--vector-ns must be at least 1, --memory-worlds at least 2")
    results = run(args.seconds, args.repeats, args.vector_window, args.vector_rounds, args.ppo_steps,
                  tuple(args.vector_ns), args.memory_worlds)
    results["stack"] = stack()  # the figures are this machine's (docs/speed.md)
    table = markdown(results) + f"\n\nMeasured on {describe(results['stack'])}."
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "benchmark.md", table + "\n")
    write_text(out / "benchmark.json", json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
