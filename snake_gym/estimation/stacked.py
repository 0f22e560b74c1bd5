"""Many gait filters stepped as one: the predict and update of N :class:`~snake_gym.estimation.ekf.GaitEKF` as
stacked array operations, each filter ending exactly where its own :meth:`~GaitEKF.step` would have left it.

    estimates = step_filters(filters, thetas, dt)        # thetas (N, n_joints); a list of N results

A vector environment has one filter per world; stepping them one by one costs each world numpy's per-call
overhead on 6 x 6 matrices, about 90 us, while the arithmetic is a few hundred flops.  :func:`step_filters`
makes each operation of :meth:`GaitEKF._predicted` and :meth:`GaitEKF._updated` one call over a leading axis of
worlds (``probes/bench_ekf.py --batched`` times it).

**Bit for bit.**  Every world's result is the one its own step gives, to the last bit, because each stacked
operation hands BLAS and LAPACK, slice by slice, the same call on the same memory layout as the filter's own:

* numpy's ``matmul`` over a stack calls, for every slice, the routine (gemm, gemv, syrk for ``A.T @ A``) its
  2-D form calls, with the same strides, so the stacks here are built with each slice laid out as the single
  filter's operands are (views of the state, the Fortran-ordered solution of ``dgesv``);
* the 3 x 3 solve is scipy's ``dgesv`` world by world, as in the filter (numpy's batched solve is another
  LAPACK build);
* element-wise operations (the gait's sines, the sums) are exactly rounded whatever the shape;
* the rest (the twin map, the symmetrisation, the finiteness and positive-definiteness checks) is the
  filter's own :meth:`~GaitEKF._commit`, world by world.

A world the stacked path does not cover takes its own :meth:`~GaitEKF.step`: one whose predicted amplitude is
below the filter's ``min_amplitude`` (the gate changes the gain's layout), and every world of a group of
filters that do not share their gait, rate decay, process noise and encoder variance.  ``tests/test_stacked.py``
compares every world's state, covariance, NIS and innovation with the one-by-one filters', to the last bit, on
drawn states, masks, twins and failures.

**Failures stay apart.**  As with :meth:`GaitEKF.step`, a world whose measurement or result is refused keeps
its state, and its entry in the returned list is the :class:`ValueError` (the others are stepped).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.linalg import lapack

from snake_gym._fast import all_finite
from snake_gym.estimation.ekf import GaitEKF, GaitEstimate
from snake_gym.gait import HALF_PI

__all__ = ["STACK_FROM", "model_key", "step_filters"]

#: The fewest filters :func:`step_filters` stacks; fewer step one by one (the same bits either way).
STACK_FROM = 3


def model_key(f: GaitEKF) -> tuple:
    """What a filter's arithmetic depends on besides its state: filters of equal keys step as one stack."""
    key = getattr(f, "_stacked_key", None)
    if key is None:
        g = f.gait
        key = (g.n_joints, g.joint_index.tobytes(), np.asarray(g._phase_offset).tobytes(), f.lam, f.psi.tobytes(),
               f.sigma, f.min_amplitude)
        f._stacked_key = key
    return key


def step_filters(filters: Sequence[GaitEKF], thetas, dt: float, uses=None) -> list[GaitEstimate | ValueError]:
    """Predict every filter ``dt`` seconds ahead and update it with its row of ``thetas`` (rad, ``(N,
    n_joints)``), as ``filters[i].step(thetas[i], dt, use=uses[i])`` would, to the last bit.

    ``uses``: None (every joint of every world), or per world None or a boolean mask of the joints to update
    with (:meth:`GaitEKF.update`).  Returns per world its new :class:`GaitEstimate`, or the ``ValueError`` that
    refused its step (its filter unchanged).

    Raises:
        ValueError: ``thetas`` or ``uses`` without one entry per filter, or a bad ``dt`` (nothing changes).
    """
    n = len(filters)
    if len(thetas) != n:
        raise ValueError(f"thetas must have one row per filter ({n}), got {len(thetas)}")
    if uses is None:
        uses = [None] * n
    elif len(uses) != n:
        raise ValueError(f"uses must have one entry per filter ({n}), got {len(uses)}")
    results: list = [None] * n
    if not n:
        return results
    GaitEKF._check_dt(dt)
    for f in filters:  # before any filter changes
        f._require_reset()
    if n < STACK_FROM:  # the stack's fixed cost is more than it saves (probes/bench_ekf.py --batched)
        return [_own_step(f, theta, dt, use) for f, theta, use in zip(filters, thetas, uses)]
    first = filters[0]
    key = model_key(first)
    try:
        rows = thetas if isinstance(thetas, np.ndarray) and thetas.dtype == float else np.asarray(thetas, dtype=float)
    except ValueError:  # rows of several lengths: filters of several models
        rows = None
    plain = (rows is not None and rows.shape == (n, first.gait.n_joints) and all(u is None for u in uses)
             and all_finite(rows))
    stacked, measured = [], []
    for i, f in enumerate(filters):
        if model_key(f) != key:
            results[i] = _own_step(f, thetas[i], dt, uses[i])
            continue
        if plain:
            measured.append((rows[i], None))
        else:
            try:
                measured.append(f._check_theta(thetas[i], uses[i]))
            except ValueError as err:
                results[i] = err
                continue
        stacked.append(i)
    if not stacked:
        return results
    F, Q = first._transition(dt)  # the first filter's F and Q, built once for the period
    X = np.stack([filters[i]._x for i in stacked])
    P = np.stack([filters[i]._P for i in stacked])
    X = np.matmul(F, X[:, :, None])[:, :, 0]  # each slice F @ x, as GaitEKF._predicted
    P = np.matmul(np.matmul(F, P), F.T) + Q
    gated = np.abs(X[:, 1]) < first.min_amplitude
    if gated.any():  # the gain's rows zeroed change its layout: those worlds step on their own
        for k in np.flatnonzero(gated).tolist():
            results[stacked[k]] = _own_step(filters[stacked[k]], thetas[stacked[k]], dt, uses[stacked[k]])
        keep = ~gated
        measured = [m for m, g in zip(measured, gated.tolist()) if not g]
        stacked = [i for i, g in zip(stacked, gated.tolist()) if not g]
        X, P = X[keep], P[keep]
        if not stacked:
            return results
    X, P, nis, innovations, failed = _updated(first, X, P, measured)
    _commit(filters, stacked, X, P, nis, innovations, failed, results)
    return results


def _commit(filters, stacked: list, X, P, nis, innovations, failed: dict, results: list) -> None:
    """:meth:`GaitEKF._commit` of every stepped world: the twin map and the checks, with the arithmetic they
    share as stacked calls; a world to map to its twin, or one whose result is not finite, commits on its own
    (the filter's own checks then say why)."""
    twin = ~((X[:, 1] >= 0.0) & (np.abs(X[:, 2]) <= HALF_PI))
    P_sym = 0.5 * (P + P.transpose(0, 2, 1))
    finite = all_finite(X) and all_finite(P_sym)
    X.flags.writeable = False
    P_sym.flags.writeable = False
    innovations.flags.writeable = False
    for k, i in enumerate(stacked):
        f = filters[i]
        if k in failed:
            results[i] = failed[k]
            continue
        if not finite or twin[k]:
            try:
                f._commit(X[k].copy(), P[k], float(nis[k]), innovations[k].copy())
                results[i] = f.estimate
            except ValueError as err:
                results[i] = err
            continue
        if lapack.dpotrf(P_sym[k])[1] != 0:
            results[i] = ValueError("the updated covariance is not positive definite or not finite; the filter "
                                    "state is unchanged")
            continue
        f._x, f._P, f._nis, f._twin_mapped, f._innovation = X[k], P_sym[k], float(nis[k]), False, innovations[k]
        results[i] = f.estimate


def _own_step(f: GaitEKF, theta, dt: float, use) -> GaitEstimate | ValueError:
    try:
        return f.step(theta, dt, use=use)
    except ValueError as err:
        return err


def _updated(f: GaitEKF, X: np.ndarray, P: np.ndarray, measured: list) -> tuple:
    """:meth:`GaitEKF._updated` over a stack of worlds (none of them gated): the stacks ``(x, P, nis,
    innovation)`` and ``{k: ValueError}`` for the worlds whose solve was singular (their rows are void)."""
    m = len(measured)
    predicted, J = f.gait.angles_and_jacobian(X[:, :3])
    Jy = np.empty((m, f.gait.n_joints, 4))
    Jy[:, :, :3] = J
    np.subtract(np.stack([theta for theta, _ in measured]), predicted, out=Jy[:, :, 3])
    innovations = Jy[:, :, 3].copy()
    innovations[~np.isfinite(innovations)] = np.nan
    for k, (_, use) in enumerate(measured):
        if use is not None:
            Jy[k][~use] = 0.0
    G = np.matmul(Jy.transpose(0, 2, 1), Jy)  # each slice Jy.T @ Jy (BLAS syrk, as the filter's)
    P_xa = P[:, :, :3]
    P_aa = P_xa[:, :3]
    B = np.matmul(G[:, :3, :3], P_aa)
    B[:, [0, 1, 2], [0, 1, 2]] += f.sigma
    # The solutions laid out as scipy's dgesv returns them (Fortran order), so that the products below see
    # each slice as the filter sees its own.
    solved = np.empty((m, 7, 3)).transpose(0, 2, 1)
    rhs = np.zeros((3, 7))
    rhs[:, 4:] = np.eye(3)
    failed = {}
    for k in range(m):
        rhs[:, :4] = G[k, :3]
        *_, x_k, info = lapack.dgesv(B[k], rhs)
        if info != 0:
            failed[k] = ValueError(f"innovation covariance is singular (LAPACK dgesv info {info})")
            solved[k] = np.eye(3, 7)  # any finite values: this world's result is discarded
        else:
            solved[k] = x_k
    Binv_A, Binv_b, Binv = solved[:, :, :3], solved[:, :, 3], solved[:, :, 4:]
    # (G[3, 3] - G[3, :3] @ (P_aa @ Binv_b)) / sigma, slice by slice
    Pb = np.matmul(P_aa, Binv_b[:, :, None])[:, :, 0]
    nis = (G[:, 3, 3] - np.matmul(G[:, 3:4, :3], Pb[:, :, None])[:, 0, 0]) / f.sigma
    X_new = X + np.matmul(P_xa, Binv_b[:, :, None])[:, :, 0]
    IKH = np.broadcast_to(f._eye6, P.shape).copy()
    IKH[:, :, :3] -= np.matmul(P_xa, Binv_A)
    KKt = np.matmul(np.matmul(P_xa, np.matmul(Binv_A, Binv.transpose(0, 2, 1))), P_xa.transpose(0, 2, 1))
    P_new = np.matmul(np.matmul(IKH, P), IKH.transpose(0, 2, 1)) + f.sigma * KKt
    return X_new, P_new, nis, innovations, failed

