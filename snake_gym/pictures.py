"""Frames of seeded episodes, and strips of them: what the robot looks like doing a task
(``scripts/render.py``).

Headless rendering needs an OpenGL backend chosen before MuJoCo is first imported: ``MUJOCO_GL=egl`` (a GPU's
or Mesa's EGL) or ``MUJOCO_GL=osmesa`` (software; slower).  A pipe's wall is drawn translucent
(:data:`snake_gym.pole.PIPE_RGBA`), so the robot shows inside it.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from snake_gym.atomic_files import save_figure


def frames(task: str, policy, seed: int, times_s, size_px: int, distance_m: float | None = None
           ) -> list[tuple[float, np.ndarray]]:
    """``(time, frame)`` at each of ``times_s`` (s) of the episode of ``task`` (an id) reset with ``seed`` under
    ``policy`` (SB3's ``predict``; its ``env_kwargs``, if any, make the environment), frames of ``size_px``
    square, the tracking camera ``distance_m`` from the robot's centre of mass (None: the environment's 1.6 m).

    Raises:
        ValueError: a time past the episode's end.
    """
    env = gym.make(task, render_mode="rgb_array", width=size_px, height=size_px, **getattr(policy, "env_kwargs", {}))
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    if max(times_s) > u.episode_duration:
        env.close()
        raise ValueError(f"the times reach {max(times_s)} s, past the episode's {u.episode_duration} s")
    env.render()  # builds the renderer and its tracking camera
    if distance_m is not None:
        u.camera.distance = float(distance_m)
    out, done, state, start, later = [], False, None, np.ones(1, dtype=bool), np.zeros(1, dtype=bool)
    for t in sorted(times_s):
        while u.sim.time_s < t - 1e-9 and not done:
            action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
            start = later
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        out.append((u.sim.time_s, env.render()))
    env.close()
    return out


#: The README's picture, one row per seeded episode: ``(task, policy, seed, times (s), what the row shows)``.
ROBOT_ROWS = (
    ("SnakeGym/PoleClimb-v2", "IV-A curvature compliance", 0, (0.0, 3.0, 6.0, 9.0),
     "climbing a 10 cm pole (IV-A curvature compliance)"),
    ("SnakeGym/PoleTransition-v2", "IV-A curvature compliance", 0, (0.0, 10.0, 20.0, 30.0),
     "through the narrowing, 10 to 5 cm (IV-A)"),
    ("SnakeGym/PoleHeld-v2", "IV-B position compliance", 0, (3.0, 4.5, 6.5, 9.0),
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


__all__ = ["ROBOT_ROWS", "frames", "strip"]
