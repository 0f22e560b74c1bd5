"""One run of every measurement (:func:`run`) and its Markdown table (:func:`markdown`), each figure beside the
speed issues' goal (:data:`~snake_gym.benchmarking.GOALS`)."""

from __future__ import annotations

import os
import platform
import time

import gymnasium as gym
import mujoco
import numpy as np

from snake_gym.benchmarking import GOALS, TASK
from snake_gym.benchmarking.single import (
    ant_reference,
    family_reset,
    pipe_against_pole,
    random_policy,
    record_constant,
    time_env,
    time_raw,
    time_reset,
)
from snake_gym.benchmarking.vectors import (
    VECTOR_NS,
    batched_end_gain,
    memory,
    ppo_wall,
    vec_bounds,
    vec_throughput,
    vector_profile,
    vector_scaling,
)
from snake_gym.estimation.ekf import GaitEKF


def run(seconds: float, repeats: int, vector_window_s: float = 1.0, vector_rounds: int = 5,
        ppo_steps: int = 100_000, vector_ns=VECTOR_NS, memory_worlds: int = 16, family_resets: int = 100,
        family_episodes: int = 10) -> dict:
    """Every measurement, at ``seconds`` of simulated time per timed run and ``repeats`` runs per figure
    (medians); the vector rows (``vector_rounds`` rounds of ``vector_window_s`` s at ``vector_ns`` worlds, 0
    rounds: none), PPO's wall time (``ppo_steps``, 0: none), memory at ``memory_worlds`` worlds, and the family's
    resets over ``family_resets`` draws against ``family_episodes`` episodes' stepping.  Returns the
    figures as the JSON ``scripts/benchmark.py`` writes."""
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
        "family_reset": family_reset(family_resets, family_episodes),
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
                             "profile": vector_profile(max(n_steps, 100)),
                             "batched_end": batched_end_gain(vector_window_s / 2, 3 * vector_rounds)}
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
    for n in ("2", "8", "16"):
        if n in prof:
            together = " (their steps ending together)" if prof[n].get("batched_end") else ""
            rows.append((f"the same in a {n}-world thread vector env{together}", f"{parts(prof[n]['parts_us'])}: "
                         f"at best {prof[n]['bound_over_one']:.2f}x one env on {prof['cores']} cores", ""))
    for n, x in v.get("batched_end", {}).items():
        if n != "default_from":
            rows.append((f"{n} worlds' steps ending together (their filters stacked) against each as its physics "
                         "ends", f"{x['together_over_apart']:.2f}x (quartiles {x['quartiles'][0]:.2f}-"
                         f"{x['quartiles'][1]:.2f})", ""))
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
    """The table of :func:`run`'s figures ``r``: a row each, with the goal met or not where there is one."""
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
        ("`reset`, the family (`PoleFamily-v1`), placements remembered",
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
