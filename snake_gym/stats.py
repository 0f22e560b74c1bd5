"""Statistics over runs: aggregate scores, stratified bootstrap intervals, probability of improvement, profiles.

The unit of comparison is the *run* (one training run of a learned policy, or one selection of a fixed
baseline), not the episode: a single run's bootstrap over its episodes measures episode noise only.  Each
policy has a ``runs x contexts`` score matrix (a run's mean success rate, or normalised return, on each
context), and the figures are those of Agarwal et al., "Deep Reinforcement Learning at the Edge of the
Statistical Precipice" (NeurIPS 2021), whose library is rliable:

* the interquartile mean (IQM: the mean of the middle 50 % of all ``runs x contexts`` scores) and the mean;
* 95 % intervals from a *stratified* bootstrap: each resample draws, for every context independently, as many
  runs with replacement as there are (percentile intervals);
* the probability of improvement ``P(X > Y)``: the average over contexts of the probability that a run of X
  scores above a run of Y (ties count one half: the Mann-Whitney U statistic over ``m n``), with a stratified
  bootstrap interval that resamples the runs of X and of Y;
* performance profiles: the fraction of ``runs x contexts`` scores above each threshold ``tau``;
* for one context, :func:`nested_interval`: the mean over runs of each run's mean over its episodes, with a
  two-level bootstrap (runs with replacement, then each drawn run's episodes with replacement), so that a
  policy of one run still has the interval of its episodes and one of many runs the spread of both.

Every policy is evaluated on the same seeds, so two policies' outcomes on a context come in pairs (seed ``k``
of one beside seed ``k`` of the other), and the paired figures use that:

* :func:`mcnemar_exact`: of the seeds where exactly one of two policies succeeds, how many went each way, and
  the exact two-sided p-value of a fair split between the two;
* :func:`paired_difference_interval`: the difference of two success rates on common seeds with Newcombe's
  score interval for paired proportions, which stays an interval when either rate is 0 or 1;
* :func:`independent_difference_interval` and :func:`rate_difference_interval`: the same difference for two
  independent samples (or two rates over a number of draws), with Newcombe's square-and-add interval of two
  Wilson intervals;
* :func:`paired_bootstrap`: the mean over seeds of the per-seed difference (of successes or of returns), with
  a bootstrap over the seeds, each drawn seed taken for both policies at once;
* :func:`stratified_paired_interval`: the same difference over runs, with a bootstrap that redraws, per
  context, each policy's runs apart and one draw of seeds for both;
* :func:`improvement_ceiling`: the largest ``P(X > Y)`` any policy can have against ``Y`` (the one of a policy
  that never fails), to stand beside a measured ``P(X > Y)`` where ``Y`` already succeeds everywhere;
* :func:`success_interval`: one cell's success rate with its Wilson interval.

Written here in numpy rather than taken from rliable 1.2.0, for two reasons: it does not import under pandas 3
(its ``arch`` dependency breaks; ``arch`` 8 drops an argument rliable passes), and its bootstrap draws from
numpy's global generator, where every draw here comes from a ``numpy.random.Generator`` the caller seeds.
``tests/test_stats.py`` checks the figures against hand-computed cases; ``probes/check_rliable.py`` compares
the point estimates with rliable's in a virtual environment with pandas < 3.
"""

from __future__ import annotations

import math
import statistics
from typing import NamedTuple

import numpy as np

#: The default number of bootstrap resamples (rliable's default is 2000 as well).
N_RESAMPLES = 2000


def _matrix(scores) -> np.ndarray:
    m = np.asarray(scores, dtype=float)
    if m.ndim == 1:
        m = m[:, None]
    if m.ndim != 2 or m.shape[0] < 1 or m.shape[1] < 1:
        raise ValueError(f"scores must be a runs x contexts matrix, got shape {np.shape(scores)}")
    if not np.all(np.isfinite(m)):
        raise ValueError("scores must be finite")
    return m


def iqm(scores) -> float:
    """Interquartile mean of all the scores of a ``runs x contexts`` matrix: ``int(n / 4)`` scores cut from each
    end of the sorted ``n`` and the rest averaged (rliable's, ``scipy.stats.trim_mean(x, 0.25)``)."""
    x = np.sort(_matrix(scores).ravel())
    cut = int(0.25 * x.size)
    return float(x[cut:x.size - cut].mean())


def mean(scores) -> float:
    """Mean of all the scores."""
    return float(_matrix(scores).mean())


AGGREGATES = {"IQM": iqm, "mean": mean}


def _resample(m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One stratified resample: per context (column), as many runs as there are, with replacement."""
    runs, contexts = m.shape
    idx = rng.integers(runs, size=(runs, contexts))
    return np.take_along_axis(m, idx, axis=0)


#: About how many numbers one block of stacked resamples holds (8 MB an array of float64): :func:`_blocks`.
_BLOCK_NUMBERS = 1 << 20


def _blocks(n_resamples: int, per_resample: int):
    """``range`` objects that split ``n_resamples`` into blocks of at most about :data:`_BLOCK_NUMBERS`
    numbers, ``per_resample`` per resample, so that a stack of resamples stays near 8 MB an array."""
    size = max(1, _BLOCK_NUMBERS // max(1, per_resample))
    return (range(start, min(start + size, n_resamples)) for start in range(0, n_resamples, size))


def _resamples(m: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` stratified resamples of ``m`` stacked, shape ``(n, runs, contexts)``: the draws of ``n`` calls of
    :func:`_resample` one after another, drawn in one call (numpy's bounded int64 integers, the default dtype,
    take the generator's 32- or 64-bit stream in order, so one call of ``n`` blocks draws what ``n`` calls of a
    block draw; not so for 8- or 16-bit dtypes, which these draws never use; checked in
    ``tests/test_stats.py``), then one indexing for all."""
    runs, contexts = m.shape
    idx = rng.integers(runs, size=(n, runs, contexts))
    return m[idx, np.arange(contexts)]


def _iqm_rows(stack: np.ndarray) -> np.ndarray:
    """:func:`iqm` of each of a stack of matrices (the first axis), the same to the last bit."""
    x = np.sort(stack.reshape(stack.shape[0], -1), axis=1)
    cut = int(0.25 * x.shape[1])
    return x[:, cut:x.shape[1] - cut].mean(axis=1)


def _mean_rows(stack: np.ndarray) -> np.ndarray:
    """:func:`mean` of each of a stack of matrices (the first axis), the same to the last bit."""
    return stack.reshape(stack.shape[0], -1).mean(axis=1)


def _rowwise(statistic):
    """The form of ``statistic`` that :func:`interval` computes over a stack of resamples at once, or None
    (any other callable is applied resample by resample).  Each gives what the statistic gives, resample for
    resample, to the last bit (numpy reduces each row as it reduces one flattened matrix: ``tests/test_stats.py``
    checks it).  Chosen by identity, so a statistic need not be hashable."""
    return _iqm_rows if statistic is iqm else _mean_rows if statistic is mean else None


def interval(scores, statistic=iqm, *, rng: np.random.Generator, n_resamples: int = N_RESAMPLES,
             confidence: float = 0.95) -> tuple[float, float, float]:
    """``(estimate, low, high)``: ``statistic`` of the matrix and its stratified bootstrap percentile interval.

    With a single run every resample is the matrix itself, so the interval is the point: it says nothing of
    the run's own variance (one run cannot)."""
    m = _matrix(scores)
    if not 0 < confidence < 1 or n_resamples < 1:
        raise ValueError("confidence must be in (0, 1) and n_resamples >= 1")
    rows = _rowwise(statistic)
    if rows is None:
        stats = np.array([statistic(_resample(m, rng)) for _ in range(n_resamples)])
    else:
        stats = np.concatenate([rows(_resamples(m, rng, len(b))) for b in _blocks(n_resamples, m.size)])
    alpha = 100 * (1 - confidence) / 2
    low, high = np.percentile(stats, [alpha, 100 - alpha])
    return float(statistic(m)), float(low), float(high)


def nested_interval(runs, *, rng: np.random.Generator, n_resamples: int = N_RESAMPLES,
                    confidence: float = 0.95) -> tuple[float, float, float]:
    """``(estimate, low, high)`` of one context's score over runs: the mean of the runs' means, where
    ``runs`` is a sequence of each run's per-episode scores (their numbers may differ), with a two-level
    bootstrap percentile interval (runs drawn with replacement, then each drawn run's episodes).  The spread
    between runs already holds their episodes' noise, so redrawing the episodes counts it twice: the interval
    errs wide (conservative), more so the fewer the episodes per run."""
    groups = [np.asarray(r, dtype=float).ravel() for r in runs]
    if not groups or any(g.size == 0 for g in groups) or not all(np.all(np.isfinite(g)) for g in groups):
        raise ValueError("nested_interval needs at least one run, each with at least one finite score")
    if not 0 < confidence < 1 or n_resamples < 1:
        raise ValueError("confidence must be in (0, 1) and n_resamples >= 1")
    k = len(groups)
    stats = np.empty(n_resamples)
    for i in range(n_resamples):
        drawn = rng.integers(k, size=k)
        stats[i] = np.mean([groups[j][rng.integers(groups[j].size, size=groups[j].size)].mean() for j in drawn])
    alpha = 100 * (1 - confidence) / 2
    low, high = np.percentile(stats, [alpha, 100 - alpha])
    return float(np.mean([g.mean() for g in groups])), float(low), float(high)


def probability_of_improvement(x, y) -> float:
    """``P(X > Y)``: over contexts, the mean probability that a run of ``x`` beats a run of ``y`` (ties half).

    ``x`` and ``y`` are ``runs x contexts`` matrices over the same contexts (their numbers of runs may differ).
    """
    a, b = _matrix(x), _matrix(y)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"x and y must score the same contexts, got {a.shape[1]} and {b.shape[1]} columns")
    greater = (a[:, None, :] > b[None, :, :]).mean(axis=(0, 1))
    ties = (a[:, None, :] == b[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(greater + 0.5 * ties))


def _improvement_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`probability_of_improvement` of each pair of a stack of resamples ``a[k]``, ``b[k]``, the same to
    the last bit (the counts of wins and ties are whole numbers, and the mean over contexts is a row's)."""
    greater = (a[:, :, None, :] > b[:, None, :, :]).mean(axis=(1, 2))
    ties = (a[:, :, None, :] == b[:, None, :, :]).mean(axis=(1, 2))
    return (greater + 0.5 * ties).mean(axis=1)


def improvement_interval(x, y, *, rng: np.random.Generator, n_resamples: int = N_RESAMPLES,
                         confidence: float = 0.95) -> tuple[float, float, float]:
    """``(P(X > Y), low, high)`` with a stratified bootstrap interval (the runs of each resampled apart)."""
    a, b = _matrix(x), _matrix(y)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"x and y must score the same contexts, got {a.shape[1]} and {b.shape[1]} columns")
    if not 0 < confidence < 1 or n_resamples < 1:
        raise ValueError("confidence must be in (0, 1) and n_resamples >= 1")
    (ra, contexts), rb = a.shape, b.shape[0]
    column = np.arange(contexts)
    parts = []
    for block in _blocks(n_resamples, ra * rb * contexts):
        # the draws of one resample of a then one of b (:func:`_resample`'s), resample by resample: where a and
        # b have as many runs, one call draws the block's (the same stream, as in :func:`_resamples`)
        if ra == rb:
            idx = rng.integers(ra, size=(len(block), 2, ra, contexts))
            idx_a, idx_b = idx[:, 0], idx[:, 1]
        else:
            drawn = [(rng.integers(ra, size=(ra, contexts)), rng.integers(rb, size=(rb, contexts))) for _ in block]
            idx_a, idx_b = np.stack([d[0] for d in drawn]), np.stack([d[1] for d in drawn])
        parts.append(_improvement_rows(a[idx_a, column], b[idx_b, column]))
    stats = np.concatenate(parts)
    alpha = 100 * (1 - confidence) / 2
    low, high = np.percentile(stats, [alpha, 100 - alpha])
    return probability_of_improvement(a, b), float(low), float(high)


def performance_profile(scores, taus) -> np.ndarray:
    """The fraction of all ``runs x contexts`` scores strictly above each ``tau`` (a run-score distribution)."""
    m = _matrix(scores)
    taus = np.asarray(taus, dtype=float)
    return (m.ravel()[None, :] > taus[:, None]).mean(axis=1)


def profile_band(scores, taus, *, rng: np.random.Generator, n_resamples: int = N_RESAMPLES,
                 confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`performance_profile` with a stratified bootstrap band: ``(profile, low, high)``, each per tau."""
    m = _matrix(scores)
    if not 0 < confidence < 1 or n_resamples < 1:
        raise ValueError("confidence must be in (0, 1) and n_resamples >= 1")
    t = np.asarray(taus, dtype=float)
    curves = np.concatenate([
        (stack.reshape(len(block), 1, -1) > t[None, :, None]).mean(axis=2)
        for block in _blocks(n_resamples, m.size * max(1, t.size))
        for stack in (_resamples(m, rng, len(block)),)])
    alpha = 100 * (1 - confidence) / 2
    low, high = np.percentile(curves, [alpha, 100 - alpha], axis=0)
    return performance_profile(m, taus), low, high


def normalised(scores, worst, best) -> np.ndarray:
    """Scores mapped per context so that ``worst`` is 0 and ``best`` 1 (each a value per context)."""
    m = _matrix(scores)
    worst, best = np.broadcast_to(np.asarray(worst, float), m.shape[1:]), np.broadcast_to(
        np.asarray(best, float), m.shape[1:])
    span = best - worst
    if np.any(span == 0):
        raise ValueError("the normalisation's worst and best coincide on a context")
    return (m - worst) / span


def wilson(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a success rate of ``successes`` in ``n`` trials (95 % at the default ``z``).

    Raises ValueError unless ``n >= 1`` and ``0 <= successes <= n``."""
    if not n >= 1 or not 0 <= successes <= n:
        raise ValueError(f"wilson needs n >= 1 trials and 0 <= successes <= n, got {successes} of {n}")
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


# Paired figures: two policies' outcomes on the same seeds.

def _z(confidence: float) -> float:
    """The standard normal quantile of a two-sided interval of ``confidence`` (1.95996... at 0.95)."""
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    return statistics.NormalDist().inv_cdf(0.5 + confidence / 2)


def _binary(outcomes, name: str) -> np.ndarray:
    """``outcomes`` as a 1-D array of 0 and 1 (from 0/1 numbers or bools), at least one."""
    a = np.asarray(outcomes)
    if a.ndim != 1 or a.size < 1:
        raise ValueError(f"{name} must be a 1-D array of at least one outcome, got shape {a.shape}")
    if a.dtype.kind not in "biuf" or not np.all((a == 0) | (a == 1)):
        raise ValueError(f"{name} must hold binary outcomes (0/1 or bool)")
    return a.astype(int)


def _binary_pair(x, y) -> tuple[np.ndarray, np.ndarray]:
    a, b = _binary(x, "x"), _binary(y, "y")
    if a.shape != b.shape:
        raise ValueError(f"x and y must be outcomes on the same seeds, got {a.size} and {b.size}")
    return a, b


def _table(x, y) -> tuple[int, int, int, int]:
    """The paired 2x2 table of binary ``x`` and ``y`` over common seeds: ``(a, b, c, d)``, the numbers of seeds
    where both succeed, only ``x``, only ``y``, neither."""
    a, b = _binary_pair(x, y)
    return (int(np.sum(a & b)), int(np.sum(a & (1 - b))), int(np.sum((1 - a) & b)),
            int(np.sum((1 - a) & (1 - b))))


def _percentile_interval(stats: np.ndarray, confidence: float) -> tuple[float, float]:
    alpha = 100 * (1 - confidence) / 2
    low, high = np.percentile(stats, [alpha, 100 - alpha])
    return float(low), float(high)


class McNemar(NamedTuple):
    """McNemar's exact test of two policies' binary outcomes on the same seeds."""

    #: The seeds where ``x`` succeeded and ``y`` failed.
    b: int
    #: The seeds where ``x`` failed and ``y`` succeeded.
    c: int
    #: The exact two-sided p-value of ``b`` successes in ``b + c`` trials of probability 1/2 (1 where
    #: ``b + c == 0``).
    pvalue: float


def mcnemar_exact(x, y) -> McNemar:
    """McNemar's exact test: are two policies' successes on the same seeds equally likely?

    ``x`` and ``y`` are 1-D arrays of binary outcomes (0/1 or bool), seed ``k`` of one paired with seed ``k``
    of the other.  Only the discordant seeds tell the policies apart: ``b`` where ``x`` alone succeeded, ``c``
    where ``y`` alone did.  Under equal success probabilities ``b`` is binomial on ``b + c`` trials at 1/2,
    and the two-sided p-value is the probability of a split at least as uneven,
    ``min(1, 2 P(B <= min(b, c)))`` (the binomial being symmetric, the same as summing every outcome no more
    likely than ``b``), computed exactly in integers; with no discordant seed it is 1."""
    _, b, c, _ = _table(x, y)
    n, k = b + c, min(b, c)
    if n == 0:
        return McNemar(b, c, 1.0)
    tail = sum(math.comb(n, i) for i in range(k + 1))
    return McNemar(b, c, min(1.0, 2 * tail / 2 ** n))


def paired_difference_interval(x, y, confidence: float = 0.95, *,
                               phi_correction: bool = True) -> tuple[float, float, float]:
    """``(difference, low, high)``: the difference ``p_x - p_y`` of two success rates on the same seeds, with
    Newcombe's hybrid score interval for paired proportions.

    R. G. Newcombe, "Improved confidence intervals for the difference between binomial proportions based on
    paired data", Statistics in Medicine 17 (1998) 2635-2650, method 10.  With the paired table ``a`` (both
    succeed), ``b`` (``x`` only), ``c`` (``y`` only), ``d`` (neither), ``n`` seeds, margins ``p_x = (a + b)/n``
    and ``p_y = (a + c)/n`` with Wilson intervals ``(l_x, u_x)`` and ``(l_y, u_y)``, and ``D = p_x - p_y``::

        low  = D - sqrt((p_x - l_x)^2 - 2 phi (p_x - l_x)(u_y - p_y) + (u_y - p_y)^2)
        high = D + sqrt((u_x - p_x)^2 - 2 phi (u_x - p_x)(p_y - l_y) + (p_y - l_y)^2)

    where ``phi`` estimates the correlation of the two outcomes: ``(ad - bc) / sqrt((a+b)(c+d)(a+c)(b+d))``,
    taken as 0 where that denominator is 0 (a margin of all successes or all failures).  With
    ``phi_correction`` (the default) the numerator ``ad - bc`` is, where positive, reduced by ``n / 2`` and
    floored at 0, as in Newcombe and Altman's chapter "Proportions and their differences" in Altman et al.
    (eds.), *Statistics with Confidence* (2nd ed., BMJ Books 2000), and in Fagerland, Lydersen and Laake,
    *Statistical Analysis of Contingency Tables* (CRC 2017), chapter 8 ("Newcombe square-and-add").  Without
    it, a table of concordant seeds only (``b = c = 0``, ``0 < a + b < n``) has ``phi = 1`` and an interval
    of width ``2 |2 p - l - u|`` alone, the asymmetry of one Wilson interval: the point 0 at ``p = 1/2``.

    Unlike the Wald interval it does not collapse to a point where both policies succeed (or fail) on every
    seed: then ``phi = 0`` and the limits are ``-(1 - l)`` and ``1 - l`` with ``l`` the Wilson lower limit of
    ``n`` in ``n`` (about -0.43 and 0.43 for 5 of 5 against 5 of 5 at 95 %).  The limits lie in [-1, 1]."""
    a, b, c, d = _table(x, y)
    z = _z(confidence)
    n = a + b + c + d
    px, py = (a + b) / n, (a + c) / n
    lx, ux = wilson(a + b, n, z)
    ly, uy = wilson(a + c, n, z)
    denominator = (a + b) * (c + d) * (a + c) * (b + d)
    numerator = a * d - b * c
    if phi_correction and numerator >= 0:
        numerator = max(numerator - n / 2, 0.0)
    phi = 0.0 if denominator == 0 else numerator / math.sqrt(denominator)
    below = math.sqrt(max(0.0, (px - lx) ** 2 - 2 * phi * (px - lx) * (uy - py) + (uy - py) ** 2))
    above = math.sqrt(max(0.0, (ux - px) ** 2 - 2 * phi * (ux - px) * (py - ly) + (py - ly) ** 2))
    difference = (b - c) / n
    return difference, max(-1.0, difference - below), min(1.0, difference + above)


def independent_difference_interval(x, y, confidence: float = 0.95) -> tuple[float, float, float]:
    """``(difference, low, high)``: the difference ``p_x - p_y`` of the success rates of two independent
    samples of binary outcomes (1-D, of any two sizes), with Newcombe's hybrid score interval for independent
    proportions (:func:`rate_difference_interval` of the two samples' rates and sizes).

    R. G. Newcombe, "Interval estimation for the difference between independent proportions: comparison of
    eleven methods", Statistics in Medicine 17 (1998) 873-890, method 10.  With Wilson intervals ``(l_x,
    u_x)`` and ``(l_y, u_y)`` of the two rates and ``D = p_x - p_y``::

        low  = D - sqrt((p_x - l_x)^2 + (u_y - p_y)^2)
        high = D + sqrt((u_x - p_x)^2 + (p_y - l_y)^2)

    the paired interval of :func:`paired_difference_interval` with ``phi = 0``.  It stays an interval where
    both samples succeed every time: then ``low = -(1 - l_x)``, about -0.28 for 10 of 10 against 10 of 10 and
    -0.071 for 50 of 50 against 50 of 50.  The limits lie in [-1, 1]."""
    a, b = _binary(x, "x"), _binary(y, "y")
    return rate_difference_interval(float(a.mean()), a.size, float(b.mean()), b.size, confidence)


def rate_difference_interval(p_x: float, n_x: int, p_y: float, n_y: int,
                             confidence: float = 0.95) -> tuple[float, float, float]:
    """``(difference, low, high)``: :func:`independent_difference_interval` from two success rates in [0, 1]
    and the numbers of independent draws behind them (``n >= 1``).  A rate may be a mean of several runs'
    outcomes on the same ``n`` draws (a fraction of a success per draw): the Wilson limits take ``p n``
    successes in ``n``, so the runs count as the draws they share, not as more draws."""
    z = _z(confidence)
    for name, p, n in (("p_x", p_x, n_x), ("p_y", p_y, n_y)):
        if not (0 <= p <= 1 and n >= 1):
            raise ValueError(f"{name} must be a rate in [0, 1] of n >= 1 draws, got {p!r} of {n!r}")
    lx, ux = wilson(min(p_x * n_x, n_x), n_x, z)
    ly, uy = wilson(min(p_y * n_y, n_y), n_y, z)
    difference = float(p_x - p_y)
    below = math.sqrt((p_x - lx) ** 2 + (uy - p_y) ** 2)
    above = math.sqrt((ux - p_x) ** 2 + (p_y - ly) ** 2)
    return difference, max(-1.0, difference - below), min(1.0, difference + above)


def _paired_scores(x, y) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.ndim != 1 or a.size < 1 or a.shape != b.shape:
        raise ValueError(f"x and y must be 1-D scores on the same seeds (at least one), got shapes "
                         f"{np.shape(x)} and {np.shape(y)}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("scores must be finite")
    return a, b


def paired_bootstrap(x, y, *, rng: np.random.Generator, n_resamples: int = N_RESAMPLES,
                     confidence: float = 0.95) -> tuple[float, float, float]:
    """``(difference, low, high)``: the mean over seeds of ``x - y`` and its paired bootstrap percentile
    interval.

    ``x`` and ``y`` are 1-D arrays of one score per seed (successes 0/1, or returns), seed ``k`` of one paired
    with seed ``k`` of the other.  Each resample draws as many seed indices as there are, with replacement,
    and takes both policies' scores on the drawn seeds, so the seeds' shared difficulty cancels in the
    difference.  Where ``x - y`` is the same on every seed the interval is that point."""
    a, b = _paired_scores(x, y)
    _z(confidence)
    if n_resamples < 1:
        raise ValueError(f"n_resamples must be >= 1, got {n_resamples}")
    diff = a - b
    stats = np.concatenate([
        diff[np.stack([rng.integers(diff.size, size=diff.size) for _ in block])].mean(axis=1)
        for block in _blocks(n_resamples, diff.size)])
    return (float(diff.mean()), *_percentile_interval(stats, confidence))


def stratified_paired_interval(x, y, *, rng: np.random.Generator, n_resamples: int = N_RESAMPLES,
                               confidence: float = 0.95) -> tuple[float, float, float]:
    """``(difference, low, high)``: the mean paired difference of two policies over runs, contexts and
    common seeds, with a stratified bootstrap percentile interval.

    ``x`` has shape ``(runs_x, contexts, seeds)`` and ``y`` ``(runs_y, contexts, seeds)``: a score per run,
    context and seed, the seeds common to both (seed ``k`` of ``x`` is seed ``k`` of ``y`` in every run and
    context) and the runs of each its own (independent training or selection runs: run ``i`` of ``x`` is not
    paired with run ``i`` of ``y``).  The difference is the mean over contexts of ``x``'s mean over its runs
    of each run's mean over seeds, less the same of ``y``.  Each resample draws, for every context apart,
    ``runs_x`` runs of ``x`` with replacement, ``runs_y`` runs of ``y`` with replacement, and ``seeds`` seeds
    with replacement, one draw of seeds for both policies in that context (which keeps the pairing)."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.ndim != 3 or b.ndim != 3 or min(a.shape) < 1 or min(b.shape) < 1:
        raise ValueError(f"x and y must be runs x contexts x seeds arrays, got shapes {np.shape(x)} and "
                         f"{np.shape(y)}")
    if a.shape[1:] != b.shape[1:]:
        raise ValueError(f"x and y must score the same contexts and seeds, got {a.shape[1:]} and {b.shape[1:]}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("scores must be finite")
    _z(confidence)
    if n_resamples < 1:
        raise ValueError(f"n_resamples must be >= 1, got {n_resamples}")
    (rx, contexts, seeds), ry = a.shape, b.shape[0]
    column = np.arange(contexts)[None, :, None, None]

    def drawn_means(m: np.ndarray, runs: np.ndarray, drawn_seeds: np.ndarray) -> np.ndarray:
        # per resample r: m[runs[r, c, i], c, drawn_seeds[r, c, k]] for every context c, drawn run i and seed k,
        # averaged over the drawn runs and seeds, then over the contexts
        return m[runs[:, :, :, None], column, drawn_seeds[:, :, None, :]].mean(axis=(2, 3)).mean(axis=1)

    parts = []
    for block in _blocks(n_resamples, contexts * seeds * max(rx, ry)):
        runs_x, runs_y, drawn_seeds = [], [], []
        for _ in block:  # each resample's three draws in this order, resample by resample
            if rx == ry:  # the runs of x then of y in one call: the same stream (as in :func:`_resamples`)
                both = rng.integers(rx, size=(2, contexts, rx))
                runs_x.append(both[0])
                runs_y.append(both[1])
            else:
                runs_x.append(rng.integers(rx, size=(contexts, rx)))
                runs_y.append(rng.integers(ry, size=(contexts, ry)))
            drawn_seeds.append(rng.integers(seeds, size=(contexts, seeds)))
        drawn = np.stack(drawn_seeds)
        parts.append(drawn_means(a, np.stack(runs_x), drawn) - drawn_means(b, np.stack(runs_y), drawn))
    stats = np.concatenate(parts)
    difference = float(a.mean(axis=(0, 2)).mean() - b.mean(axis=(0, 2)).mean())
    return (difference, *_percentile_interval(stats, confidence))


def improvement_ceiling(y) -> float:
    """The probability of improvement :func:`probability_of_improvement` that a policy scoring 1.0 in every
    run on every context would have against ``y``, a ``runs x contexts`` matrix of success rates in [0, 1].

    Ties count one half, so against a baseline that succeeds everywhere even a perfect policy gets only 0.5;
    on a context where ``y``'s runs succeed with a rate ``r`` of them at 1.0 the ceiling is ``1 - r / 2``.
    Report it beside a measured ``P(X > Y)`` wherever baselines tie at 100 %: a ``P(X > Y)`` near 0.5 there
    is the most any policy could show, not a failure to improve."""
    m = _matrix(y)
    if np.any((m < 0) | (m > 1)):
        raise ValueError("y must hold success rates in [0, 1]")
    return probability_of_improvement(np.ones_like(m), m)


def success_interval(successes, confidence: float = 0.95) -> tuple[float, float, float]:
    """``(rate, low, high)``: one cell's success rate over its seeds, a 1-D array of binary outcomes, with the
    Wilson score interval of :func:`wilson` at ``confidence``, clipped to [0, 1] (5 of 5 gives about
    (1.0, 0.566, 1.0) at 95 %)."""
    s = _binary(successes, "successes")
    k, n = int(s.sum()), s.size
    low, high = wilson(k, n, _z(confidence))
    return k / n, max(0.0, low), min(1.0, high)
