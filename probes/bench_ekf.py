"""Benchmark: the cost of the gait EKF, and (``--lag``) the phase lag it leaves against psi_phi.

    python probes/bench_ekf.py [--steps 20000] [--repeats 5] [--lag] [--batched 2 8 16]

Prints the median over repeats of the wall time per call, on one core.  ``--batched N ...`` times one
predict + update of N filters as stacked numpy calls (:func:`snake_gym.estimation.stacked.step_filters`, what
the thread vector env does when its worlds' steps end together) against N steps of :class:`GaitEKF`, and says
how far the stacked results are from the filters' own (none: docs/speed.md).  At 20 Hz feedback the budget per step
is 50 ms.  Figures are machine dependent; docs/speed.md quotes the ones measured on the project's machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from snake_gym.estimation import GaitEKF, fit_gait
from snake_gym.estimation.stacked import step_filters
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


def batched_rows(gait, log, ns, steps: int, repeats: int) -> list[str]:
    """For each N: the filters' steps one by one against one :func:`~snake_gym.estimation.stacked.step_filters`
    of them all (us a world), and the largest difference between their states and covariances after one step
    from the log's states."""
    k = log.theta.shape[0]
    lines = [f"{'N':>4s} {'one by one (us/world)':>22s} {'stacked (us/world)':>19s} {'max |dx|':>10s} "
             f"{'max |dP|':>10s} {'bit-identical':>14s}"]
    for n in ns:
        filters = [GaitEKF(gait) for _ in range(n)]
        for j, f in enumerate(filters):
            f.reset(log.alpha[(37 * j) % k], log.alpha_dot[(37 * j) % k])
        thetas = np.stack([log.theta[(37 * j + 1) % k] for j in range(n)])
        states = [(f._x, f._P) for f in filters]

        def restore():
            for f, (x, P) in zip(filters, states):
                f._x, f._P = x, P

        step_filters(filters, thetas, 0.05)
        x_b, P_b = np.stack([f._x for f in filters]), np.stack([f._P for f in filters])
        restore()
        for j, f in enumerate(filters):
            f.step(thetas[j], 0.05)
        x_1, P_1 = np.stack([f._x for f in filters]), np.stack([f._P for f in filters])
        dx, dP = float(np.abs(x_b - x_1).max()), float(np.abs(P_b - P_1).max())
        one = per_call_us(lambda i: [f.step(thetas[j], 0.05) for j, f in enumerate(filters)], max(steps // n, 10),
                          repeats, setup=restore) / n
        stacked = per_call_us(lambda i: step_filters(filters, thetas, 0.05), max(steps // n, 10), repeats,
                              setup=restore) / n
        same = np.array_equal(x_b, x_1) and np.array_equal(P_b, P_1)
        lines.append(f"{n:4d} {one:22.1f} {stacked:19.1f} {dx:10.1e} {dP:10.1e} {str(same):>14s}")
    return lines


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--lag", action="store_true", help="also sweep psi_phi and print the phase lag")
    parser.add_argument("--batched", type=int, nargs="*", metavar="N",
                        help="also time N filters stepped as stacked numpy calls (default N: 2 8 16)")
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
    print(f"Measured on {describe(stack())}")  # OPENBLAS_NUM_THREADS=N sets the BLAS threads (docs/speed.md)

    if args.batched is not None:
        print("\none predict + update of N filters, one by one (GaitEKF.step) and stacked (step_filters):")
        print("\n".join(batched_rows(gait, log, args.batched or [2, 8, 16], args.steps, args.repeats)))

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
