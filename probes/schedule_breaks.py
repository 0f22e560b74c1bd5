"""Where the shipped scheduled rho breaks: PipeTransition at twice its duration (60 s), beside the best single
fixed rho, on the fixed table's first evaluation seeds.

    python probes/schedule_breaks.py [--seeds 5] [--duration 60]

For each policy and seed (100000 up) it prints whether the episode succeeded and fell, when the centre of mass
first passed the narrowing (``time_to_success_s``), when the episode ended, the highest and the last centre-of-
mass height, and the mean squeeze ``rho_A``, push ``rho_phi`` and amplitude estimate ``A_est`` (rad) over the
control steps after the first success: what the law commands in the narrower bore, where it lets go.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import snake_gym  # noqa: F401  (registers the tasks)
from baselines import family_fixed_offsets, scheduled_rho
from snake_gym.evaluation import run_episode

TASK = "SnakeGym/PipeTransition-v1"
SEED_START = 100000
A_EST = 2  # the observation's index of A_est (OBSERVATION_ELEMENTS)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--duration", type=float, default=60.0, help="episode duration (s); the task's is 30")
    args = parser.parse_args(argv)
    policies = {"scheduled rho": scheduled_rho(TASK), "fixed rho (family)": family_fixed_offsets(TASK)}
    print("policy | seed | success | fell | passed at (s) | ended at (s) | highest, last com (m) | "
          "after passing: rho_A, rho_phi, A_est (rad)")
    for name, policy in policies.items():
        env = gym.make(TASK, episode_duration=args.duration, **dict(getattr(policy, "env_kwargs", {}) or {}))
        for seed in range(SEED_START, SEED_START + args.seeds):
            heights, after = [], []
            last_obs = {}

            def on_step(obs, reward, terminated, truncated, info, _after=after, _heights=heights, _last=last_obs):
                _heights.append(float(info["com_height"]))
                if info["is_success"] and "obs" in _last:
                    action = policy.predict(_last["obs"], deterministic=True)[0]
                    rho_a, rho_phi = env.unwrapped.offsets_from_action(action)
                    _after.append((rho_a, rho_phi, float(_last["obs"][A_EST])))
                _last["obs"] = obs

            record = run_episode(env, policy, seed, on_step=on_step)
            means = np.mean(after, axis=0) if after else (np.nan,) * 3
            print(f"{name} | {seed} | {record.success} | {record.fell} | {record.time_to_success_s:.1f} | "
                  f"{record.duration_s:.1f} | {max(heights):.2f}, {heights[-1]:.2f} | "
                  f"{means[0]:.3f}, {means[1]:.3f}, {means[2]:.3f}", flush=True)
        env.close()


if __name__ == "__main__":
    main()
