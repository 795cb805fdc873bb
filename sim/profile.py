"""Minimum-jerk time scaling, shared by the human's hand and the arm's paths."""

from __future__ import annotations

import numpy as np


def min_jerk(s: np.ndarray | float) -> np.ndarray | float:
    """s ↦ 10s³ − 15s⁴ + 6s⁵ on s clamped to [0, 1]: 0 → 0, 1 → 1, zero velocity and
    acceleration at both ends. Scalars in, scalars out (in plain float arithmetic: the arm
    asks for one value per physics step, where numpy's per-call overhead would dominate)."""
    if np.ndim(s) == 0:
        t = min(max(float(s), 0.0), 1.0)
        return t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
    a = np.clip(s, 0.0, 1.0)
    return a * a * a * (10.0 - 15.0 * a + 6.0 * a * a)
