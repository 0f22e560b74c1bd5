"""Benchmark: what a simulated step costs, from raw MuJoCo to vectorised environments, in one run.

    python scripts/benchmark.py [--seconds 20] [--repeats 5] [--out outputs/benchmark]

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
* MuJoCo's own per-stage timers (``data.timer``) per physics step during the raw replay.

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
         "vec2_over_vec1": 1.70, "family_reset_share": 0.10}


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


# ------------------------------------------------------------------------------------------- memory (children)
def child_memory(kind: str) -> None:
    """Run in a fresh interpreter: one env, or a 2-worker SubprocVecEnv, for 200 steps; print peak RSS (MB)."""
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
def run(seconds: float, repeats: int) -> dict:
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
    }
    rnd = random_policy(lambda: gym.make(TASK), 5 * n_steps, repeats)
    results["random_policy"] = {**rnd, "over_constant": rnd["steps_per_s"] / constant_rate}
    results["ant_v5"] = ant_reference(5 * n_steps, repeats)
    results["subproc_vec_env"] = {**vec_throughput(n_steps, repeats), **vec_bounds(n_steps)}
    results["peak_rss_mb"] = {"one_env": memory("one")["total_mb"], "vec_env_2_workers": memory("vec")}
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
    parser.add_argument("--child-memory", choices=("one", "vec"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child_memory:
        child_memory(args.child_memory)
        return
    if args.seconds <= 0 or args.repeats < 1:
        parser.error("--seconds must be positive and --repeats at least 1")
    results = run(args.seconds, args.repeats)
    results["stack"] = stack()  # the figures are this machine's (README, "Speed")
    table = markdown(results) + f"\n\nMeasured on {describe(results['stack'])}."
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "benchmark.md", table + "\n")
    write_text(out / "benchmark.json", json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
