"""Checks of user arguments: each failure is a ``ValueError`` that names the argument and its valid range."""

from __future__ import annotations

import numpy as np


def real_arg(name: str, value, ok, valid: str) -> float:
    """``value`` as a float if it is a finite real number (not a bool) with ``ok(value)``; else a
    ``ValueError`` naming the argument and its valid range."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be {valid}, got {value!r}")
    v = float(value)
    if not (np.isfinite(v) and ok(v)):
        raise ValueError(f"{name} must be {valid}, got {value!r}")
    return v


def int_arg(name: str, value, ok, valid: str) -> int:
    """``value`` as an int if it is an integer (not a bool) with ``ok(value)``; else a ``ValueError``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or not ok(int(value)):
        raise ValueError(f"{name} must be {valid}, got {value!r}")
    return int(value)
