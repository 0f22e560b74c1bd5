"""Small array checks for the control loop's hot path, where numpy's Python-level wrappers (``.sum()``,
``.all()``, ``np.clip``) cost more than the arithmetic."""

from __future__ import annotations

import math

import numpy as np


def all_finite(a: np.ndarray) -> bool:
    """True if every entry of the float array ``a`` is finite: ``a . a`` is finite only then (one C call), and
    where it overflowed the entries are tested one by one."""
    flat = a.reshape(-1)
    return math.isfinite(flat @ flat) or bool(np.isfinite(flat).all())
