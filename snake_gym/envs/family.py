"""The family: the distributions of contexts ``SnakeGym/PoleFamily-v0`` draws from, one per split.

The family's distributions (lengths in m, times in s; ``U(a, b)`` uniform):

=====================  ===================================================================================
split                  what it draws (each kind with equal probability)
=====================  ===================================================================================
``train``              on diameters ``5, 6, ..., 15 cm`` (:data:`TRAIN_DIAMETERS_M`):
                       *constant*: a pole of one diameter, episode ``U(10, 20)``;
                       *step*: an ordered pair of different diameters (narrowing or widening) that one
                       ``nu`` wraps (:func:`common_window`), the change at ``U(1.15, 1.45)``, episode
                       ``U(35, 55)``; *taper*: the same pairs, over ``U(0.25, 0.75)``, episode ``U(45, 65)``;
                       *held*: a constant pole and a person's hand on link 0 from ``U(2, 6)`` for ``U(2, 4)``,
                       episode ``U(12, 20)``
``test_interpolation`` the same kinds and ranges on diameters ``5.5, 6.5, ..., 14.5 cm``
                       (:data:`INTERPOLATION_DIAMETERS_M`), which ``train`` never draws
``test_pipe``          *inside a pipe*, which no other split draws: a constant pipe of inner diameter
                       ``24, 26, ..., 32 cm`` (:data:`PIPE_SPLIT_DIAMETERS_M`), episode ``U(10, 20)``; a step or
                       a taper between two different bores of ``24, 26, 28, 30 cm`` at ``nu`` 0.20, as
                       ``train``'s (the change at ``U(1.15, 1.45)``, taper ``U(0.25, 0.75)``, episodes
                       ``U(35, 55)`` and ``U(45, 65)``)
``test_extrapolation`` *outside*: a constant pole of 4-4.5 or 16-20 cm, or a step or taper between a diameter
                       inside 5-15 cm and one outside it, where one ``nu`` wraps both;
                       *two changes*: two steps on one pole (three training diameters, the first at
                       ``U(1.15, 1.35)``, the second ``U(0.4, 0.6)`` above it), episode ``U(55, 75)``;
                       *held at a change*: a step of training diameters and a hand from ``U(16, 24)`` s,
                       when the paper's controllers are near the change, for ``U(2, 4)``, episode ``U(45, 65)``
=====================  ===================================================================================

Each split is a :class:`FamilyDistribution` (:data:`FAMILY_SPLITS` by name); a pole with changes is climbed at
:func:`~snake_gym.envs.windows.climbing_nu` of its diameters, a pipe with changes at
:data:`~snake_gym.envs.context.PIPE_TRANSITION_NU`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from snake_gym.envs.context import (
    MIN_CHANGE_HEIGHT_M,
    PIPE_TRANSITION_NU,
    ContextDistribution,
    EpisodeContext,
    change_context,
    constant_context,
)
from snake_gym.envs.windows import common_window, wrap_window
from snake_gym.hand import HumanHand
from snake_gym.hold import HoldConfig
from snake_gym.pole import DEFAULT_SHOULDER_M

#: The training split's diameters (m): 5-15 cm every cm.
TRAIN_DIAMETERS_M = tuple(round(0.05 + 0.01 * k, 4) for k in range(11))
#: The interpolation split's diameters (m): 5.5-14.5 cm, between the training ones.
INTERPOLATION_DIAMETERS_M = tuple(round(0.055 + 0.01 * k, 4) for k in range(10))
#: Diameters outside the training band (m) for the extrapolation split (those the table says wrap).
OUTSIDE_DIAMETERS_M = (0.04, 0.045, 0.16, 0.17, 0.18, 0.19, 0.20)


def _uniform(rng, low: float, high: float) -> float:
    return float(low + (high - low) * rng.random())


def _hand(start_s: float, duration_s: float) -> HoldConfig:
    return HoldConfig(link=0, grip="hand", start_s=start_s, duration_s=duration_s, hand=HumanHand())


@functools.cache
def _pairs(diameters: tuple[float, ...], others: tuple[float, ...] | None = None) -> tuple[tuple[float, float], ...]:
    """Ordered pairs of different diameters (both from ``diameters``, or one from each of ``diameters`` and
    ``others``) that one nu wraps, both ways."""
    if others is None:
        candidates = [(a, b) for a in diameters for b in diameters if a != b]
    else:
        candidates = [p for a in diameters for b in others for p in ((a, b), (b, a))]
    return tuple(p for p in candidates if common_window(p) is not None)


@functools.cache
def _triples(diameters: tuple[float, ...]) -> tuple[tuple[float, float, float], ...]:
    return tuple((a, b, c) for a in diameters for b in diameters for c in diameters
                 if a != b and b != c and common_window((a, b, c)) is not None)


#: The kinds of each split of the family, drawn with equal probability.
FAMILY_KINDS = {"train": ("constant", "step", "taper", "held"),
                "test_interpolation": ("constant", "step", "taper", "held"),
                "test_extrapolation": ("outside", "two changes", "held at a change"),
                "test_pipe": ("pipe constant", "pipe step", "pipe taper")}
#: The ``test_pipe`` split's bores (m): constant pipes, and the changes' (between any two of the first four, which
#: ``PIPE_TRANSITION_NU`` wraps at every start phase: ``tests/test_context.py``).
PIPE_SPLIT_DIAMETERS_M = (0.24, 0.26, 0.28, 0.30, 0.32)
PIPE_SPLIT_CHANGE_DIAMETERS_M = (0.24, 0.26, 0.28, 0.30)


@dataclass(frozen=True, repr=False)
class FamilyDistribution(ContextDistribution):
    """One split of the family (the table in this module's docstring): ``"train"``, ``"test_interpolation"``,
    ``"test_extrapolation"`` or ``"test_pipe"`` (inside a pipe)."""

    split: str = "train"

    def __post_init__(self):
        if self.split not in FAMILY_KINDS:
            raise ValueError(f"the family's splits are {sorted(FAMILY_KINDS)}, got {self.split!r}")

    @property
    def name(self):
        """The split's name (``split``), as tables and ``info`` call the distribution."""
        return self.split

    def _diameters(self) -> tuple[float, ...]:
        return INTERPOLATION_DIAMETERS_M if self.split == "test_interpolation" else TRAIN_DIAMETERS_M

    def sample(self, rng) -> EpisodeContext:
        """Draw a kind of the split (:data:`FAMILY_KINDS`, equally likely), then its diameters, change heights,
        taper length, hold and duration as the module docstring's table gives."""
        kinds = FAMILY_KINDS[self.split]
        kind = kinds[int(rng.integers(len(kinds)))]
        diameters = self._diameters()
        pick = lambda options: options[int(rng.integers(len(options)))]
        if kind == "pipe constant":
            return constant_context(pick(PIPE_SPLIT_DIAMETERS_M), _uniform(rng, 10.0, 20.0), pipe=True)
        if kind in ("pipe step", "pipe taper"):
            bores = PIPE_SPLIT_CHANGE_DIAMETERS_M
            pair = pick([(a, b) for a in bores for b in bores if a != b])
            height = _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.3)
            if kind == "pipe step":
                return change_context(pair, height, _uniform(rng, 35.0, 55.0), nu=PIPE_TRANSITION_NU, pipe=True)
            return change_context(pair, height, _uniform(rng, 45.0, 65.0), length_m=_uniform(rng, 0.25, 0.75),
                                  nu=PIPE_TRANSITION_NU, pipe=True)
        if kind == "constant":
            return constant_context(pick(diameters), _uniform(rng, 10.0, 20.0))
        if kind == "held":
            start, length = _uniform(rng, 2.0, 6.0), _uniform(rng, 2.0, 4.0)
            return constant_context(pick(diameters), _uniform(rng, 12.0, 20.0), hold=_hand(start, length))
        if kind in ("step", "taper"):
            pair = pick(_pairs(diameters))
            height = _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.3)
            if kind == "step":
                return change_context(pair, height, _uniform(rng, 35.0, 55.0))
            return change_context(pair, height, _uniform(rng, 45.0, 65.0), length_m=_uniform(rng, 0.25, 0.75))
        if kind == "outside":
            outside = tuple(d for d in OUTSIDE_DIAMETERS_M if wrap_window(d) is not None)
            which = int(rng.integers(3))
            if which == 0:
                return constant_context(pick(outside), _uniform(rng, 10.0, 20.0))
            pair = pick(_pairs(TRAIN_DIAMETERS_M, outside))
            height = _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.3)
            if which == 1:
                return change_context(pair, height, _uniform(rng, 35.0, 55.0))
            return change_context(pair, height, _uniform(rng, 45.0, 65.0), length_m=_uniform(rng, 0.25, 0.75))
        if kind == "two changes":
            triple = pick(_triples(TRAIN_DIAMETERS_M))
            first = _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.2)
            second = first + DEFAULT_SHOULDER_M + _uniform(rng, 0.4, 0.6)
            return change_context(triple, (first, second), _uniform(rng, 55.0, 75.0))
        # held at a change
        pair = pick(_pairs(TRAIN_DIAMETERS_M))
        hold = _hand(_uniform(rng, 16.0, 24.0), _uniform(rng, 2.0, 4.0))
        return change_context(pair, _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.3),
                              _uniform(rng, 45.0, 65.0), hold=hold)


#: The family's distributions by name.
FAMILY_SPLITS = {split: FamilyDistribution(split) for split in FAMILY_KINDS}


__all__ = ["FAMILY_KINDS", "FAMILY_SPLITS", "INTERPOLATION_DIAMETERS_M", "OUTSIDE_DIAMETERS_M",
           "PIPE_SPLIT_CHANGE_DIAMETERS_M", "PIPE_SPLIT_DIAMETERS_M", "TRAIN_DIAMETERS_M", "FamilyDistribution"]
