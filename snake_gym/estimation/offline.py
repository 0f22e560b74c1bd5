"""Run the gait EKF over a recorded joint-angle log, as a real robot records one.  Needs numpy only.

Log formats (read by :func:`load_joint_log`):

* **CSV**: one row per sample, the time stamp (s) first, then one column per joint, head first (joint 0 is
  lateral, see :mod:`snake_gym.gait`).  The first line may be a header (no field of it a number); any other
  non-numeric field is an error naming its line.  ``#`` starts a comment; an empty field is a missing angle.
* **.npz**: arrays ``t`` (shape ``(K,)``, s) and ``theta`` (shape ``(K, n_joints)``).

Angles are radians unless ``angle_unit="deg"``.  Time stamps must be strictly increasing; the filter uses the
measured difference between them, so irregular logging is fine.  Rows with a missing (non-finite) angle are
an error naming the row, unless ``skip_bad_rows`` is set: then the filter only predicts through them and the
output marks them with ``updated = 0``.

Command line::

    snake-gym-estimate log.csv -o estimates.csv [--alpha0 PHI A NU] [--deg] [--skip-bad-rows]

With no ``--alpha0`` the filter starts from a least-squares fit to the first row (:func:`fit_gait`).  The
output has, per row, ``t, phi, A, nu, phi_dot, A_dot, nu_dot``, their standard deviations, ``nis`` and
``updated``; ``.npz`` output holds the same columns as arrays plus the full covariances ``cov`` ``(K, 6, 6)``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from snake_gym.atomic_files import replacing
from snake_gym.estimation.ekf import DEFAULT_LAMBDA, DEFAULT_PSI, DEFAULT_SIGMA, GaitEKF
from snake_gym.estimation.fit import fit_gait
from snake_gym.gait import HelixGait

STATE_NAMES = ("phi", "A", "nu", "phi_dot", "A_dot", "nu_dot")
OUTPUT_COLUMNS = ("t", *STATE_NAMES, *(f"std_{name}" for name in STATE_NAMES), "nis", "updated")


def check_log(t: np.ndarray, theta: np.ndarray, where: str = "") -> None:
    """Raise a ``ValueError`` (prefixed ``where``) unless ``t`` ``(K,)`` and ``theta`` ``(K, n_joints)`` have
    matching shapes, at least one sample, and finite, strictly increasing time stamps."""
    if t.ndim != 1 or theta.ndim != 2 or theta.shape[0] != t.shape[0]:
        raise ValueError(f"{where}expected t of shape (K,) and theta of shape (K, n_joints), got {t.shape} and "
                         f"{theta.shape}")
    if t.size == 0:
        raise ValueError(f"{where}the log has no samples")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{where}non-finite time stamp at row {int(np.flatnonzero(~np.isfinite(t))[0])}")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        raise ValueError(f"{where}time stamps must strictly increase; row {bad[0] + 1} (t = {t[bad[0] + 1]}) "
                         f"does not follow row {bad[0]} (t = {t[bad[0]]})")


def load_joint_log(path, angle_unit: str = "rad") -> tuple[np.ndarray, np.ndarray]:
    """Read a joint-angle log; returns ``(t, theta)`` with ``t`` ``(K,)`` in s and ``theta`` ``(K, n)`` in rad."""
    path = Path(path)
    if angle_unit not in ("rad", "deg"):
        raise ValueError(f"angle_unit must be 'rad' or 'deg', got {angle_unit!r}")
    if path.suffix == ".npz":
        with np.load(path) as data:
            missing = {"t", "theta"} - set(data.files)
            if missing:
                raise ValueError(f"{path}: .npz log needs arrays 't' and 'theta'; missing {sorted(missing)}, "
                                 f"found {sorted(data.files)}")
            t, theta = np.asarray(data["t"], dtype=float), np.asarray(data["theta"], dtype=float)
    else:
        t, theta = _read_csv(path)
    check_log(t, theta, f"{path}: ")
    if angle_unit == "deg":
        theta = np.deg2rad(theta)
    return t, theta


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read_csv(path: Path) -> tuple[np.ndarray, np.ndarray]:
    rows, first = [], True
    with open(path, encoding="utf-8") as handle:
        for line_no, line in enumerate(handle, start=1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            fields = [f.strip() for f in line.split(",")]
            try:
                values = [float(f) if f else float("nan") for f in fields]
            except ValueError:
                if first and not any(_is_number(f) for f in fields):
                    first = False
                    continue  # the header: only the first line, and only if nothing in it is a number
                raise ValueError(f"{path}:{line_no}: not a number in {line!r}") from None
            first = False
            if rows and len(values) != len(rows[0]):
                raise ValueError(f"{path}:{line_no}: {len(values)} columns, earlier rows have {len(rows[0])}")
            rows.append(values)
    if not rows:
        raise ValueError(f"{path}: no numeric rows")
    data = np.array(rows)
    if data.shape[1] < 5:
        raise ValueError(f"{path}: need a time column and at least 4 joint columns, got {data.shape[1]} columns")
    return data[:, 0], data[:, 1:]


def run_ekf_on_log(
    t,
    theta,
    alpha0=None,
    alpha_dot0=None,
    skip_bad_rows: bool = False,
    **ekf_kwargs,
) -> dict[str, np.ndarray]:
    """Filter a log.  ``t`` ``(K,)`` s, ``theta`` ``(K, n_joints)`` rad; returns arrays keyed by
    :data:`OUTPUT_COLUMNS` plus ``cov`` ``(K, 6, 6)``.  ``ekf_kwargs`` go to :class:`GaitEKF`.

    Raises:
        ValueError: shapes that do not match, no samples, time stamps that are not finite and strictly
            increasing (:func:`check_log`), or a non-finite joint angle without ``skip_bad_rows``.
    """
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    check_log(t, theta)
    gait = HelixGait(theta.shape[1])
    ekf = GaitEKF(gait, **ekf_kwargs)
    finite_rows = np.all(np.isfinite(theta), axis=1)
    if not skip_bad_rows and not finite_rows.all():
        row = int(np.flatnonzero(~finite_rows)[0])
        raise ValueError(f"row {row} (t = {t[row]}) has a non-finite joint angle; pass skip_bad_rows=True "
                         "(--skip-bad-rows) to predict through such rows")
    if alpha0 is None:
        if not finite_rows.any():
            raise ValueError("no row has all joint angles finite: nothing to start the filter from")
        alpha0 = fit_gait(gait, theta[np.argmax(finite_rows)]).alpha
    ekf.reset(alpha0, alpha_dot0)
    n = t.size
    states, covs = np.empty((n, 6)), np.empty((n, 6, 6))
    nis, updated = np.full(n, np.nan), finite_rows.astype(float)
    for k in range(n):
        if k > 0:
            ekf.predict(t[k] - t[k - 1])
        est = ekf.update(theta[k]) if finite_rows[k] else ekf.estimate
        states[k], covs[k], nis[k] = est.state, est.cov, est.nis
    out = {"t": t}
    std = np.sqrt(np.diagonal(covs, axis1=1, axis2=2))
    for i, name in enumerate(STATE_NAMES):
        out[name] = states[:, i]
        out[f"std_{name}"] = std[:, i]
    out["nis"], out["updated"], out["cov"] = nis, updated, covs
    return out


def save_estimates(path, result: dict[str, np.ndarray]) -> None:
    """Write :func:`run_ekf_on_log`'s result as CSV (columns :data:`OUTPUT_COLUMNS`) or ``.npz`` (all arrays)."""
    path = Path(path)
    with replacing(path) as tmp:  # never half-written (snake_gym.atomic_files)
        if path.suffix == ".npz":
            np.savez(tmp, **result)
            return
        table = np.column_stack([result[name] for name in OUTPUT_COLUMNS])
        np.savetxt(tmp, table, delimiter=",", header=",".join(OUTPUT_COLUMNS), comments="", fmt="%.9g")


def main(argv=None) -> int:
    """Command-line entry point (``snake-gym-estimate``)."""
    parser = argparse.ArgumentParser(prog="snake-gym-estimate", description=__doc__.split("\n\n")[0])
    parser.add_argument("log", help="joint-angle log: .csv (t, theta_0..theta_n-1) or .npz (t, theta)")
    parser.add_argument("-o", "--output", required=True, help="where to write the estimates (.csv or .npz)")
    parser.add_argument("--alpha0", nargs=3, type=float, metavar=("PHI", "A", "NU"),
                        help="initial gait (rad, rad, rad/joint); default: a fit to the first row")
    parser.add_argument("--phi-rate0", type=float, default=0.0, help="initial phi rate (rad/s)")
    parser.add_argument("--deg", action="store_true", help="the log's angles are in degrees")
    parser.add_argument("--skip-bad-rows", action="store_true", help="predict through rows with missing angles")
    parser.add_argument("--lam", type=float, default=DEFAULT_LAMBDA, help="rate decay per step")
    parser.add_argument("--psi", type=float, nargs=3, default=DEFAULT_PSI, metavar=("PHI", "A", "NU"),
                        help="process noise intensities")
    parser.add_argument("--sigma", type=float, default=DEFAULT_SIGMA, help="encoder variance (rad^2)")
    args = parser.parse_args(argv)
    try:
        t, theta = load_joint_log(args.log, angle_unit="deg" if args.deg else "rad")
        result = run_ekf_on_log(t, theta, alpha0=args.alpha0, alpha_dot0=[args.phi_rate0, 0.0, 0.0],
                                skip_bad_rows=args.skip_bad_rows, lam=args.lam, psi=args.psi, sigma=args.sigma)
        save_estimates(args.output, result)
    except (OSError, ValueError) as exc:
        print(f"snake-gym-estimate: error: {exc}", file=sys.stderr)
        return 2
    nis = result["nis"][result["updated"] > 0]
    print(f"{t.size} samples, {theta.shape[1]} joints -> {args.output}; final alpha = "
          f"({result['phi'][-1]:.4f}, {result['A'][-1]:.4f}, {result['nu'][-1]:.4f}); mean NIS {np.nanmean(nis):.1f} "
          f"(expect about {theta.shape[1]})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
