"""Compute the table of spatial frequencies at which the default robot wraps each pole diameter of a grid.

For every diameter on the grid (m), the window ``[nu_low, nu_high]`` (rad/joint) of the ``nu`` at which the
placement (:func:`~snake_gym.kinematics.helix_for_pole` at fixed ``nu``) succeeds at every one of the
environments' start phases ``k pi / 12``: below ``nu_low`` the narrow pole would need ``A > pi/2``, above
``nu_high`` the chain would not go round.  A pole with several diameters can be climbed at one ``nu`` (only
``A`` adapts) if and only if the windows of its diameters overlap; :mod:`snake_gym.envs.context` reads the table
to draw such poles without solving a single placement.  The edges are found by bisection to 1e-4 rad/joint (:func:`snake_gym.envs.windows.solve_window`).

    python probes/wrap_windows.py            # writes snake_gym/envs/data/wrap_windows.json (about 8 min)
    python probes/wrap_windows.py --check 5  # re-solves 5 random entries and compares (a minute)
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from snake_gym.envs.windows import (  # noqa: E402
    WINDOW_TOLERANCE as TOLERANCE,
    WRAP_WINDOW_GRID_M,
    WRAP_WINDOWS_PATH,
    solve_window,
)
from snake_gym.provenance import commit, stack  # noqa: E402


def window(diameter: float) -> tuple[float, float] | None:
    """``(nu_low, nu_high)`` for ``diameter`` (m) and the default robot, or None if no nu wraps it at every
    phase (:func:`snake_gym.envs.windows.solve_window`, the library's one definition)."""
    return solve_window(diameter)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--check", type=int, default=0, metavar="N",
                        help="re-solve N random entries of the shipped table and compare, instead of writing it")
    args = parser.parse_args(argv)
    if args.check:
        table = json.loads(WRAP_WINDOWS_PATH.read_text())["windows"]
        rng = np.random.default_rng()
        keys = rng.choice(sorted(table), size=min(args.check, len(table)), replace=False)
        bad = 0
        for key in keys:
            got = window(float(key))
            want = table[key]
            same = (got is None and want is None) or (got is not None and want is not None
                                                       and np.allclose(got, want, atol=2 * TOLERANCE))
            bad += not same
            print(f"{key} m: shipped {want}, solved {got}: {'ok' if same else 'DIFFERS'}")
        return 1 if bad else 0
    started = time.perf_counter()
    diameters = [float(d) for d in WRAP_WINDOW_GRID_M]
    with ProcessPoolExecutor(args.workers) as pool:
        windows = list(pool.map(window, diameters))
    for d, w in zip(diameters, windows):
        print(f"{d:.3f} m: {w}")
    record = {"command": "python probes/wrap_windows.py", "tolerance_rad_per_joint": TOLERANCE,
              "wall_s": time.perf_counter() - started, "commit": commit(), "stack": stack(),
              "windows": {f"{d:.4f}": (None if w is None else [round(w[0], 6), round(w[1], 6)])
                          for d, w in zip(diameters, windows)}}
    WRAP_WINDOWS_PATH.write_text(json.dumps(record, indent=1) + "\n")
    print(f"wrote {WRAP_WINDOWS_PATH} in {record['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
