"""Benchmark: the cost of the gait EKF, and (``--lag``) the phase lag it leaves against psi_phi.

    python scripts/bench_ekf.py [--steps 20000] [--repeats 5] [--lag]

Prints the median over repeats of the wall time per call, on one core.  At 20 Hz feedback the budget per step
is 50 ms.  Figures are machine dependent; the README quotes the ones measured on the project's machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from snake_gym.estimation import GaitEKF, fit_gait
from snake_gym.estimation.synthetic import rolling_helix
from snake_gym.gait import HelixGait, wrap_angle
from snake_gym.provenance import describe, stack


def per_call_us(fn, n: int, repeats: int, setup=None) -> float:
    """Median over ``repeats`` of the time per call of ``fn(i)``, ``i < n``; ``setup()`` (untimed) before each."""
    times = []
    for _ in range(repeats):
        if setup is not None:
            setup()
        t0 = time.perf_counter()
        for i in range(n):
            fn(i)
        times.append((time.perf_counter() - t0) / n)
    return 1e6 * float(np.median(times))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--lag", action="store_true", help="also sweep psi_phi and print the phase lag")
    args = parser.parse_args(argv)

    gait = HelixGait(16)
    log = rolling_helix(gait, np.random.default_rng(0), duration_s=20.0)
    thetas, k = log.theta, log.theta.shape[0]
    ekf = GaitEKF(gait)
    alpha = log.alpha[0]

    def fresh():  # every timing starts from a filter on the log's first state, not one the last row left
        ekf.reset(log.alpha[0], log.alpha_dot[0])

    def timed(fn):
        return per_call_us(fn, args.steps, args.repeats, setup=fresh)

    rows = [
        ("GaitEKF.step (predict + update)", timed(lambda i: ekf.step(thetas[i % k], 0.05))),
        ("GaitEKF.predict", timed(lambda i: ekf.predict(0.05))),
        ("GaitEKF.update", timed(lambda i: ekf.update(thetas[i % k]))),
        ("HelixGait.angles_and_jacobian", per_call_us(lambda i: gait.angles_and_jacobian(alpha), args.steps, args.repeats)),
        ("fit_gait (one-off grid + refine)", per_call_us(lambda i: fit_gait(gait, thetas[i % k]), 200, args.repeats)),
    ]
    print(f"{'operation':36s} {'us/call':>10s}")
    for name, us in rows:
        print(f"{name:36s} {us:10.1f}")
    print(f"EKF step uses {rows[0][1] / 50e3:.3%} of a 20 Hz control period")
    print(f"Measured on {describe(stack())}")  # OPENBLAS_NUM_THREADS=N sets the BLAS threads (README, "Speed")

    if args.lag:
        print("\nphase lag at phi rate 1 rad/s (mean over t > 3 s of a 20 s run), psi_A = 1e-2, psi_nu = 1e-3:")
        print(f"{'psi_phi':>10s} {'lag (rad)':>10s} {'rms (rad)':>10s} {'mean NIS':>9s}")
        for psi_phi in (1e-4, 1e-3, 1e-2, 1e-1, 1.0):
            f = GaitEKF(gait, psi=(psi_phi, 1e-2, 1e-3))
            f.reset(log.alpha[0], log.alpha_dot[0])
            t_prev, phi, nis = 0.0, np.empty(k), np.empty(k)
            for j, (t, theta) in enumerate(zip(log.t, thetas)):
                e = f.step(theta, t - t_prev)
                phi[j], nis[j], t_prev = e.alpha[0], e.nis, t
            late = log.t > 3.0
            err = wrap_angle(log.alpha[late, 0] - phi[late])
            print(f"{psi_phi:10.0e} {err.mean():10.4f} {np.sqrt(np.mean(err**2)):10.4f} {nis[late].mean():9.1f}")


if __name__ == "__main__":
    main()
