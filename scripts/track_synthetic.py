"""Run the gait EKF on a synthetic rolling-helix log and print how well it tracks (the Quickstart's main job).

The truth rolls at 1 rad/s while its amplitude rises from 1.1 to 1.35 rad around t = 10 s, as the shape
tightens on a narrowing pole; joint angles carry 0.01 rad of encoder noise and arrive at 20 Hz with +-10 %
jitter.  The filter starts from the commanded gait, which is off the truth.

    python scripts/track_synthetic.py [--seed 0] [--duration 20] [--csv log.csv]

``--csv`` also writes the synthetic joint-angle log in the format ``snake-gym-estimate`` reads.
"""

from __future__ import annotations

import argparse

import numpy as np

from snake_gym.estimation import GaitEKF
from snake_gym.estimation.synthetic import rolling_helix
from snake_gym.gait import PAPER_RHO_PHI_RAD, HelixGait, wrap_angle


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=20.0, help="seconds")
    parser.add_argument("--csv", help="also write the synthetic joint-angle log here")
    args = parser.parse_args(argv)

    gait = HelixGait(16)
    log = rolling_helix(gait, np.random.default_rng(args.seed), duration_s=args.duration)
    if args.csv:
        header = ",".join(["t"] + [f"theta_{i}" for i in range(gait.n_joints)])
        np.savetxt(args.csv, np.column_stack([log.t, log.theta]), delimiter=",", header=header, comments="")

    commanded = np.array([0.3, 1.25, 0.32])  # what an operator asked for: ahead in phase, tighter, other nu
    ekf = GaitEKF(gait)
    ekf.reset(commanded, alpha_dot0=[1.0, 0.0, 0.0])
    est, nis, t_prev = np.empty((log.t.size, 3)), np.empty(log.t.size), 0.0
    for k, (t, theta) in enumerate(zip(log.t, log.theta)):
        e = ekf.step(theta, t - t_prev)
        est[k], nis[k], t_prev = e.alpha, e.nis, t

    err = est - log.alpha
    err[:, 0] = wrap_angle(err[:, 0])
    tol = np.array([0.03, 0.01, 0.005])
    outside = np.any(np.abs(err) > tol, axis=1)
    if outside[-1]:
        print(f"EKF on a synthetic rolling helix: not converged within {log.t[-1]:.2f} s "
              f"(|err| < {tol[0]} rad, {tol[1]} rad, {tol[2]} rad/joint); try a longer --duration")
        return
    converged_at = log.t[np.flatnonzero(outside)[-1] + 1] if outside.any() else log.t[0]
    settled = log.t > converged_at
    rms = np.sqrt(np.mean(err[settled] ** 2, axis=0))
    worst = np.abs(err[settled]).max(axis=0)
    print(f"EKF on a synthetic rolling helix: {log.t.size} samples over {log.t[-1]:.1f} s, "
          f"{gait.n_joints} joints, seed {args.seed}")
    print(f"  converged (|err| < {tol[0]} rad, {tol[1]} rad, {tol[2]} rad/joint) after {converged_at:.2f} s")
    print(f"  after that:        {'phi (rad)':>12} {'A (rad)':>12} {'nu (rad/jt)':>12}")
    print(f"  rms error          {rms[0]:12.4f} {rms[1]:12.4f} {rms[2]:12.4f}")
    print(f"  max |error|        {worst[0]:12.4f} {worst[1]:12.4f} {worst[2]:12.4f}")
    print(f"  mean phase lag     {np.mean(-err[settled, 0]):12.4f} rad (paper's rho_phi: 0.05 or "
          f"{PAPER_RHO_PHI_RAD:.3f} rad, by reading)")
    print(f"  mean NIS           {np.mean(nis[settled]):12.2f} (consistent filter: about {gait.n_joints})")


if __name__ == "__main__":
    main()
