"""The ranges of the estimate's elements that the scheduled rho reads, round poles and inside pipes: where its
features' centres and scales (``baselines/scheduled.py``) come from.

    python probes/schedule_features.py [--episodes 12]

Plays ``--episodes`` draws of the family's ``train`` split with the best single fixed rho (its pooled setting,
:func:`baselines.family_fixed_offsets`) from seeds 19000 up (a block of the selection range that no selection
run or fit uses), and prints the 1st, 10th, 50th, 90th and 99th percentiles over every control step of
``A_est``, ``nu_est``, ``phi_dot_est`` and ``A_dot_est``, round a pole and inside a pipe apart.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import snake_gym
from baselines import family_fixed_offsets
from snake_gym.envs.outputs import WALL_INDEX

#: The elements read, by their index in the observation (``OBSERVATION_ELEMENTS``).
ELEMENTS = {"A_est": 2, "nu_est": 3, "phi_dot_est": 4, "A_dot_est": 5}
SEED_START = 19000


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=12)
    args = parser.parse_args(argv)
    policy, started = family_fixed_offsets(), time.perf_counter()
    steps: dict[str, list] = {"pole": [], "pipe": []}
    for seed in range(SEED_START, SEED_START + args.episodes):
        env = gym.make(snake_gym.FAMILY_ID, **policy.env_kwargs)
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
            steps["pipe" if obs[WALL_INDEX] else "pole"].append(obs[list(ELEMENTS.values())])
            done = terminated or truncated
        env.close()
    print(f"{policy!r}, {args.episodes} draws of {snake_gym.FAMILY_ID} train from seed {SEED_START} "
          f"({time.perf_counter() - started:.0f} s)")
    for where, rows in steps.items():
        if not rows:
            continue
        m = np.array(rows)
        print(f"\n{where}: {len(m)} control steps")
        print("percentile | " + " | ".join(ELEMENTS))
        for q in (1, 10, 50, 90, 99):
            print(f"{q} | " + " | ".join(f"{v:.3f}" for v in np.percentile(m, q, axis=0)))


if __name__ == "__main__":
    main()
