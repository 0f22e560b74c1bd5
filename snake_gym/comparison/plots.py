"""The comparison's plots over runs: performance profiles with their bootstrap bands, and each run's success
per context."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from snake_gym import stats
from snake_gym.atomic_files import save_figure


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def profile_plot(success: dict, path: Path, *, rng, title: str, ylabel: str, keep=None, highlight=None,
                 distinct_colours: bool = False) -> None:
    """Each row's performance profile of success rates over its ``runs x columns`` (the columns it has an entry
    on, and of those the ones ``keep(j)`` keeps), with a 95 % stratified bootstrap band (500 resamples from
    ``rng``), into ``path``; ``highlight`` (a row) drawn thicker, ``distinct_colours`` for up to 20 rows."""
    plt = _pyplot()
    taus = np.linspace(0, 1, 101)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if distinct_colours:
        ax.set_prop_cycle(color=plt.cm.tab20.colors[::2] + plt.cm.tab20.colors[1::2])  # 20 colours, none twice
    for row, m in success.items():
        m = np.asarray(m, dtype=float)
        js = [j for j in range(m.shape[1]) if not np.isnan(m[:, j]).any() and (keep is None or keep(j))]
        curve, low, high = stats.profile_band(m[:, js], taus, rng=rng, n_resamples=500)
        width = {} if highlight is None else {"lw": 2.2 if row == highlight else 1}
        ax.step(taus, curve, where="post", label=f"{row} ({m.shape[0]} x {len(js)})", **width)
        ax.fill_between(taus, low, high, step="post", alpha=0.15)
    ax.set_xlabel("success rate tau")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=6)
    save_figure(fig, path)
    plt.close(fig)


def runs_plot(grid, labels, names, path: Path, title: str) -> None:
    """A ``rows x columns`` grid of success rates (each run's per context) as a coloured table, into ``path``."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(12, 0.45 * len(labels) + 2.6))
    ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
    for (i, j), v in np.ndenumerate(grid):
        ax.text(j, i, f"{v:.2f}".lstrip("0") if v < 1 else "1", ha="center", va="center", fontsize=6)
    ax.set_xticks(np.arange(len(names)), names, rotation=70, ha="right", fontsize=6)
    ax.set_yticks(np.arange(len(labels)), labels, fontsize=7)
    ax.set_title(title)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
