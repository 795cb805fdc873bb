"""Top-down tool poses (cube angles are `sim.angles`'s)."""

from __future__ import annotations

import math

import numpy as np


def tool_down(squeeze_angle: float) -> np.ndarray:
    """Tool rotation (3, 3) with z pointing down and the jaws closing along `squeeze_angle`.

    The tool's y axis (the squeeze direction) lies in the table plane at `squeeze_angle` from
    world x; x completes the right-handed frame.
    """
    c, s = math.cos(squeeze_angle), math.sin(squeeze_angle)
    return np.array([[-s, c, 0.0], [c, s, 0.0], [0.0, 0.0, -1.0]])


def tool_squeeze_angle(rotation: np.ndarray) -> float:
    """Inverse of tool_down for a rotation whose y axis is (nearly) horizontal."""
    return math.atan2(rotation[1, 1], rotation[0, 1])
