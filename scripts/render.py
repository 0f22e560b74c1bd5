"""Render frames of seeded episodes into PNG strips: what the robot looks like doing a task.

    MUJOCO_GL=egl python scripts/render.py --task SnakeGym/PipeClimb-v0 [--policy NAME] [--seed 0]
        [--times 0 4 8] [--size 360] [--distance 1.0] [--out docs/figures/pipe_climb.png]
    MUJOCO_GL=egl python scripts/render.py --robot [--out docs/figures/robot.png]

``--robot`` renders the picture at the top of the README and of the docs site (:data:`ROBOT_ROWS`): a row
of frames each of the climb, the narrowing and the hand's hold, one seeded episode a row.

The episode is the task's at its defaults, reset with ``--seed`` under ``--policy`` (a baseline's name, as
:func:`baselines.resolve_baseline` takes; default the paper's IV-A curvature compliance), and a frame is taken
from the environment's tracking camera (``render_mode="rgb_array"``) at each of ``--times`` (s of simulated time;
0 is the settled robot after reset).  A pipe's wall is drawn translucent (:data:`snake_gym.pole.PIPE_RGBA`), so
the robot shows inside it.  Headless rendering needs an OpenGL backend: ``MUJOCO_GL=egl`` (a GPU's or Mesa's
EGL) or ``MUJOCO_GL=osmesa`` (software; slower); MuJoCo reads the variable when it is first imported.
This script sets ``egl`` unless the variable is already set, so ``MUJOCO_GL=osmesa python scripts/render.py``
picks OSMesa.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo is first imported

import gymnasium as gym  # noqa: E402

import snake_gym  # noqa: E402,F401  (registers the ids)
from baselines import resolve_baseline  # noqa: E402
from snake_gym.atomic_files import save_figure  # noqa: E402


def frames(task: str, policy_name: str, seed: int, times, size: int, distance: float | None = None
           ) -> list[tuple[float, np.ndarray]]:
    """``(time, frame)`` at each of ``times`` (s) of the episode, the tracking camera ``distance`` m from the
    robot's centre of mass (None: the environment's 1.6 m); a time past the episode's end is refused."""
    policy = resolve_baseline(policy_name, task)
    env = gym.make(task, render_mode="rgb_array", width=size, height=size, **getattr(policy, "env_kwargs", {}))
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    if max(times) > u.episode_duration:
        raise SystemExit(f"--times reach {max(times)} s, past the episode's {u.episode_duration} s")
    env.render()  # builds the renderer and its tracking camera
    if distance is not None:
        u._camera.distance = float(distance)
    out, done = [], False
    for t in sorted(times):
        while u.sim.time_s < t - 1e-9 and not done:
            action, _ = policy.predict(obs, deterministic=True)
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        out.append((u.sim.time_s, env.render()))
    env.close()
    return out


#: The README's picture, one row per seeded episode: ``(task, policy, seed, times (s), what the row shows)``.
ROBOT_ROWS = (
    ("SnakeGym/PoleClimb-v1", "IV-A curvature compliance", 0, (0.0, 3.0, 6.0, 9.0),
     "climbing a 10 cm pole (IV-A curvature compliance)"),
    ("SnakeGym/PoleTransition-v1", "IV-A curvature compliance", 0, (0.0, 10.0, 20.0, 30.0),
     "through the narrowing, 10 to 5 cm (IV-A)"),
    ("SnakeGym/PoleHeld-v1", "IV-B position compliance", 0, (3.0, 4.5, 6.5, 9.0),
     "held by a person's hand, yielding, then climbing on (IV-B)"),
)


def strip(plt, rows, path: Path, title: str | None = None) -> None:
    """Save ``rows`` (each ``(label, [(time, frame), ...])``) as one figure of a row of frames per label."""
    n = max(len(shots) for _, shots in rows)
    fig, axes = plt.subplots(len(rows), n, figsize=(2.1 * n, 2.25 * len(rows)), squeeze=False)
    for (label, shots), line in zip(rows, axes):
        for ax in line:
            ax.axis("off")
        for ax, (t, image) in zip(line, shots):
            ax.imshow(image)
            ax.set_title(f"t = {t:.1f} s", fontsize=8)
        line[0].text(0.0, 1.16, label, transform=line[0].transAxes, fontsize=9, fontweight="bold")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.78 if title else 0.93, wspace=0.04,
                        hspace=0.35)
    save_figure(fig, path, dpi=100)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", default="SnakeGym/PipeClimb-v0", choices=sorted(snake_gym.TASK_IDS))
    parser.add_argument("--policy", default="IV-A curvature compliance")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--times", type=float, nargs="+", default=[0.0, 4.0, 8.0])
    parser.add_argument("--size", type=int, default=360, help="frame width and height (px)")
    parser.add_argument("--distance", type=float, default=1.0, help="camera distance from the robot (m)")
    parser.add_argument("--robot", action="store_true",
                        help="the README's picture: the climb, the narrowing and the hold (ROBOT_ROWS); "
                             "--size and --distance apply, the task, policy, seed and times are the rows'")
    parser.add_argument("--out", help="the PNG written (default docs/figures/pipe_climb.png; with --robot "
                                      "docs/figures/robot.png)")
    args = parser.parse_args(argv)
    if min(args.times) < 0 or args.size < 16 or not args.distance > 0:
        parser.error("--times must be >= 0, --size at least 16 and --distance positive")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if args.robot:
        out = Path(args.out or ROOT / "docs" / "figures" / "robot.png")
        rows = [(label, frames(task, policy, seed, times, args.size, args.distance))
                for task, policy, seed, times, label in ROBOT_ROWS]
        strip(plt, rows, out)
    else:
        out = Path(args.out or ROOT / "docs" / "figures" / "pipe_climb.png")
        shots = frames(args.task, args.policy, args.seed, args.times, args.size, args.distance)
        strip(plt, [("", shots)], out, title=f"{args.task}, {args.policy}, seed {args.seed}")
    print(f"wrote {out} ({out.stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
