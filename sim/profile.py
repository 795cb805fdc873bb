"""Minimum-jerk time scaling, shared by the human's hand and the arm's paths."""

from __future__ import annotations

import numpy as np


def min_jerk(s: np.ndarray | float) -> np.ndarray | float:
    """s ↦ 10s³ − 15s⁴ + 6s⁵ on s clamped to [0, 1]: 0 → 0, 1 → 1, zero velocity and
    acceleration at both ends. Scalars in, scalars out."""
    t = np.clip(s, 0.0, 1.0)
    value = t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
    return float(value) if np.ndim(value) == 0 else value
