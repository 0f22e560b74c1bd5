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

Written here in numpy rather than taken from rliable 1.2.0, for two reasons: it does not import under pandas 3
(its ``arch`` dependency breaks; ``arch`` 8 drops an argument rliable passes), and its bootstrap draws from
numpy's global generator, where every draw here comes from a ``numpy.random.Generator`` the caller seeds.
``tests/test_stats.py`` checks the figures against hand-computed cases; ``probes/check_rliable.py`` compares
the point estimates with rliable's in a virtual environment with pandas < 3.
"""

from __future__ import annotations

import math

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


def interval(scores, statistic=iqm, *, rng: np.random.Generator, n_resamples: int = N_RESAMPLES,
             confidence: float = 0.95) -> tuple[float, float, float]:
    """``(estimate, low, high)``: ``statistic`` of the matrix and its stratified bootstrap percentile interval.

    With a single run every resample is the matrix itself, so the interval is the point: it says nothing of
    the run's own variance (one run cannot)."""
    m = _matrix(scores)
    if not 0 < confidence < 1 or n_resamples < 1:
        raise ValueError("confidence must be in (0, 1) and n_resamples >= 1")
    stats = np.array([statistic(_resample(m, rng)) for _ in range(n_resamples)])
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


def improvement_interval(x, y, *, rng: np.random.Generator, n_resamples: int = N_RESAMPLES,
                         confidence: float = 0.95) -> tuple[float, float, float]:
    """``(P(X > Y), low, high)`` with a stratified bootstrap interval (the runs of each resampled apart)."""
    a, b = _matrix(x), _matrix(y)
    stats = np.array([probability_of_improvement(_resample(a, rng), _resample(b, rng))
                      for _ in range(n_resamples)])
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
    curves = np.array([performance_profile(_resample(m, rng), taus) for _ in range(n_resamples)])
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
    """The Wilson score interval of a success rate of ``successes`` in ``n`` trials (95 % at the default ``z``)."""
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half
