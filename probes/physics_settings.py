"""Which physics settings keep the simulation's results, and what each costs: the evidence behind the defaults.

    python probes/physics_settings.py [--starts 3] [--json out.json] [--widening] [--pipe-staves]
    python probes/physics_settings.py --pipe-staves-only | --pipe-settles

Two tables, each run from the same placements and noise seeds (start ``k``: phase ``k pi/3``, seed ``k``):

1. Options that should not change the physics, at a 2 ms step: the pole's constant stretches as cylinders
   or capsules (:mod:`snake_gym.pole`), MuJoCo's dense or sparse Jacobian, the energy flag on or off.
2. The physics step, with the chosen options: 1 ms (the reference) to 5 ms, steps that divide the 50 ms
   control period.

Each row gives the paper's two controllers' climb speeds on a 10 cm pole (IV-A: curvature compliance at an
open-loop 1 rad/s; IV-B: position compliance, rho_phi = 0.05 rad; 8 s, fitted over t > 2 s), the hand's peak
and median force while IV-B is held (``hold_sim``: link 0 from 4 to 7 s; median from 0.5 s after it closes),
the median pole contact force under IV-A, and the wall time of one physics step (median over the rows' IV-A
runs, including the control loop's Python).  Deviations are against the first row of each table.  The
acceptance limits of the speed issue: climb speeds within 2 % of the 1 ms reference, hold forces within 5 %.

``--widening`` adds a third table (about a minute and a half): curvature compliance up the 5 -> 10 cm step and
taper for 40 s at 1, 2 and 2.5 ms on both pole builds, final and highest centre-of-mass height per start.
Which start gets past the change differs between settings that agree everywhere else: the widening outcome
is not converged in the physics step.

``--pipe-staves`` adds a fourth (about a minute): how many staves a pipe's wall needs
(:class:`snake_gym.pole.PipeProfile`), curvature compliance in 26 and 32 cm pipes for 8 s with walls of 12-48
staves, climb speed and contact force against 48 staves', and the wall time of a control step (the control
loop included) and its share in MuJoCo's collision stage.

``--pipe-settles`` prints the evidence for the pipe's shape rule and bore range (about 30 s): how far the robot
slides in its settle (mm, per start phase) inside 22, 26 and 30 cm pipes placed along ``A = 3, 4, 5 nu`` at 6
phases ``k pi / 6``, and along the default ``A = 5 nu`` in 22-38 cm pipes at the environments' 12 phases
``k pi / 12`` (a slide over 20 mm: it does not grip).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import mujoco
import numpy as np

from snake_gym.atomic_files import write_text
from snake_gym.controllers import CurvatureCompliance, PositionCompliance
from snake_gym.experiments import (HOLD_DURATION_S, HOLD_START_S, climb_speed, climbing_sim, hold_sim, rollout,
                                   transition_sim)


def configure(sim, *, sparse: bool, energy: bool):
    """Set the Jacobian and the energy flag on a built simulation (its pole was chosen when it was built)."""
    opt = sim.model.opt
    opt.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE if sparse else mujoco.mjtJacobian.mjJAC_DENSE
    if energy:
        opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    else:
        opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    return sim


def measure(starts, *, dt: float, primitive: str, sparse: bool, energy: bool) -> dict:
    iv_a, iv_b, peak, median, normal, step_us = [], [], [], [], [], []
    for k in starts:
        kw = dict(physics_dt_s=dt, pole_primitive=primitive, phi0=k * np.pi / 3)
        sim = configure(climbing_sim(0.10, **kw), sparse=sparse, energy=energy)
        t0 = time.perf_counter()
        run = rollout(sim, CurvatureCompliance(0.1, 1.0), 8.0, seed=k)
        # Wall time per physics step, the 1 s settle included (it is physics steps too).
        step_us.append((time.perf_counter() - t0) / ((8.0 + sim.config.settle_s) / dt) * 1e6)
        iv_a.append(climb_speed(run, 2.0))
        normal.append(np.median(run.contact_normal_force_n[run.t > 2.0]))
        iv_b.append(climb_speed(rollout(sim, PositionCompliance(0.1, 0.05), 8.0, seed=k), 2.0))
        held = configure(hold_sim(0.10, **kw), sparse=sparse, energy=energy)
        run = rollout(held, PositionCompliance(0.1, 0.05), HOLD_START_S + HOLD_DURATION_S + 1.0, seed=k)
        window = (run.t >= HOLD_START_S) & (run.t < HOLD_START_S + HOLD_DURATION_S)
        peak.append(run.hold_force_n[window].max())
        median.append(np.median(run.hold_force_n[window & (run.t >= HOLD_START_S + 0.5)]))
    return {"iv_a_cm_s": list(np.array(iv_a) * 100), "iv_b_cm_s": list(np.array(iv_b) * 100),
            "hold_peak_n": peak, "hold_median_n": median, "normal_force_n": normal,
            "step_us": float(np.median(step_us))}


def widening(starts) -> list[str]:
    """Final / highest centre-of-mass height (m) per start, curvature compliance over a widening for 40 s."""
    lines = ["\n### Widening 5 -> 10 cm at 1.15 m, curvature compliance, 40 s: final / highest height (m) per "
             "start\n", "| profile | physics step | pole | " + " | ".join(f"start {k}" for k in starts) + " |",
             "|---|---|---|" + "---|" * len(starts)]
    for profile in ("step", "taper"):
        for dt in (0.001, 0.002, 0.0025):
            for primitive in ("capsule", "cylinder"):
                cells = []
                for k in starts:
                    sim = transition_sim(0.05, 0.10, profile=profile, pole_primitive=primitive,
                                         phi0=k * np.pi / 3, physics_dt_s=dt)
                    run = rollout(sim, CurvatureCompliance(0.1, 1.0), 40.0, seed=k)
                    cells.append(f"{run.com_height_m[-1]:.2f} / {run.com_height_m.max():.2f}")
                lines.append(f"| {profile} | {dt * 1000:g} ms | {primitive} | " + " | ".join(cells) + " |")
    return lines


def pipe_staves(starts) -> list[str]:
    """Climb speed, contact force and cost against the number of staves of a pipe's wall."""
    import dataclasses

    from snake_gym.experiments import pipe_sim

    counts = (12, 16, 24, 32, 48)
    rows = {}
    for n in counts:
        speeds, forces, step_ms, collision_us = [], [], [], []
        for d in (0.26, 0.32):
            for k in starts:
                sim = pipe_sim(d, phi0=k * np.pi / 3)
                sim = type(sim)(dataclasses.replace(sim.config, pole=dataclasses.replace(sim.config.pole, staves=n)),
                                seed=k)
                run = rollout(sim, CurvatureCompliance(0.1, 1.0), 8.0, seed=k)
                speeds.append(climb_speed(run, 2.0) * 100)
                forces.append(float(np.median(run.contact_normal_force_n)))
                step_ms.append(1e3 * run.wall_s / len(run.t))
                m, data = sim.model, sim.data
                t0 = time.perf_counter()
                for _ in range(200):
                    mujoco.mj_collision(m, data)
                collision_us.append(1e6 * (time.perf_counter() - t0) / 200)
        rows[n] = (speeds, forces, float(np.median(step_ms)), float(np.median(collision_us)))
    ref_speed, ref_force = np.array(rows[counts[-1]][0]), np.array(rows[counts[-1]][1])
    lines = ["\n### A pipe's wall: how many staves (curvature compliance, 26 and 32 cm, 8 s)\n",
             "| staves | climb (cm/s), mean | largest deviation from 48 staves | median contact force (N) | "
             "largest deviation | control step (ms) | collision, one call at the end (us) |",
             "|---|---|---|---|---|---|---|"]
    for n, (speeds, forces, ms, coll) in rows.items():
        dv = 100 * np.max(np.abs(np.array(speeds) / ref_speed - 1))
        df = 100 * np.max(np.abs(np.array(forces) / ref_force - 1))
        lines.append(f"| {n} | {np.mean(speeds):.2f} | {dv:.1f} % | {np.mean(forces):.0f} | {df:.1f} % | {ms:.2f} | "
                     f"{coll:.0f} |")
    return lines


def pipe_settles() -> list[str]:
    """The settle's slide (mm) inside pipes, by shape rule and by bore (the module docstring)."""
    import warnings

    from snake_gym.kinematics import helix_for_pipe
    from snake_gym.pole import PipeProfile
    from snake_gym.robot import SnakeRobotConfig
    from snake_gym.sim import SimConfig, SnakePoleSim

    robot = SnakeRobotConfig()

    def slides(diameter, phases, nu=None):
        out = []
        for phi in phases:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # a slide is what is measured here
                sim = SnakePoleSim(SimConfig(pole=PipeProfile.constant(diameter, 4.0), phi0=phi, nu=nu))
                sim.reset()
            out.append(1000 * sim.settle_drop_m)
        return out

    lines = ["\n### Inside a pipe: the settle's slide (mm) by shape rule, 6 phases k pi/6\n",
             "| bore | A = k nu | nu (rad/joint) | slide per phase (mm) | phases over 20 mm |", "|---|---|---|---|---|"]
    six = [k * np.pi / 6 for k in range(6)]
    for d in (0.22, 0.26, 0.30):
        for k in (3.0, 4.0, 5.0):
            nu = helix_for_pipe(d, robot.module_length_m, robot.module_radius_m, amplitude_per_nu=k).nu
            mm = slides(d, six, nu)
            lines.append(f"| {d * 100:.0f} cm | {k:g} | {nu:.3f} | {' '.join(f'{v:.0f}' for v in mm)} | "
                         f"{sum(v > 20 for v in mm)} |")
    lines += ["\n### Inside a pipe: the settle's slide (mm) along A = 5 nu, the 12 start phases k pi/12\n",
              "| bore | largest slide (mm) | phases over 20 mm |", "|---|---|---|"]
    twelve = [k * np.pi / 12 for k in range(12)]
    for d in np.arange(0.22, 0.381, 0.02):
        mm = slides(float(d), twelve)
        lines.append(f"| {d * 100:.0f} cm | {max(mm):.1f} | {sum(v > 20 for v in mm)} |")
    return lines


def table(title: str, rows: list[tuple[str, dict]]) -> list[str]:
    """Markdown: means over starts, and the largest per-start deviation from the first row (%)."""
    ref = rows[0][1]
    keys = ("iv_a_cm_s", "iv_b_cm_s", "hold_peak_n", "hold_median_n", "normal_force_n")

    def cell(values, base):
        dev = 100 * np.max(np.abs(np.array(values) / np.array(base) - 1))
        return f"{np.mean(values):.3f} ({dev:.2f} %)"

    lines = [f"\n### {title}\n",
             "| setting | IV-A climb (cm/s) | IV-B climb (cm/s) | held peak force (N) | held median force (N) | "
             "median contact force, IV-A (N) | physics step (us) | speed-up |",
             "|---|---|---|---|---|---|---|---|"]
    for name, r in rows:
        cells = " | ".join(cell(r[k], ref[k]) for k in keys)
        lines.append(f"| {name} | {cells} | {r['step_us']:.0f} | {ref['step_us'] / r['step_us']:.2f}x |")
    lines.append("\n(in brackets: the largest deviation of any start from the first row's same start)")
    return lines


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--starts", type=int, default=3, help="placements (phase k pi/3, noise seed k)")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    parser.add_argument("--widening", action="store_true", help="add the widening table (about 90 s more)")
    parser.add_argument("--pipe-staves", action="store_true", help="add the pipe wall's stave table (about 60 s)")
    parser.add_argument("--pipe-staves-only", action="store_true", help="run only the pipe wall's stave table")
    parser.add_argument("--pipe-settles", action="store_true",
                        help="run only the pipe's settle tables (shape rule, bore range; about 30 s)")
    args = parser.parse_args(argv)
    if args.pipe_settles:
        print("\n".join(pipe_settles()))
        return
    if args.pipe_staves_only:
        print("\n".join(pipe_staves(range(args.starts))))
        return
    starts = range(args.starts)
    wall = time.perf_counter()
    options = [
        ("cylinder, dense, energy on (before)", dict(primitive="cylinder", sparse=False, energy=True)),
        ("cylinder, sparse, energy off", dict(primitive="cylinder", sparse=True, energy=False)),
        ("capsule, dense, energy on", dict(primitive="capsule", sparse=False, energy=True)),
        ("capsule, sparse, energy off (chosen)", dict(primitive="capsule", sparse=True, energy=False)),
    ]
    rows1 = [(name, measure(starts, dt=0.002, **kw)) for name, kw in options]
    chosen = dict(primitive="capsule", sparse=True, energy=False)
    rows2 = [(f"{dt * 1000:g} ms", measure(starts, dt=dt, **chosen)) for dt in (0.001, 0.002, 0.0025, 0.003125,
                                                                                   0.005)]
    load = os.getloadavg()[0]
    lines = table("Options at a 2 ms step (the same physics?)", rows1)
    lines += table("Physics step, capsule pole, sparse Jacobian, energy off (converged?)", rows2)
    if args.widening:
        lines += widening(starts)
    if args.pipe_staves:
        lines += pipe_staves(starts)
    lines.append(f"\n{args.starts} starts; load average {load:.2f} on {os.cpu_count()} cores; "
                 f"{time.perf_counter() - wall:.0f} s")
    print("\n".join(lines))
    if args.json:
        write_text(args.json, json.dumps({"options_2ms": dict(rows1), "timestep": dict(rows2), "load_average": load},
                                         indent=1))


if __name__ == "__main__":
    main()
