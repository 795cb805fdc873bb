"""Top-down tool poses and yaw arithmetic for cubes (a cube's yaw is defined mod 90 deg)."""

from __future__ import annotations

import math

import numpy as np

QUARTER: float = math.pi / 2


def wrap(angle: float, period: float = 2 * math.pi) -> float:
    """The angle in [-period/2, period/2)."""
    return (angle + period / 2) % period - period / 2


def yaw_error(yaw: float, target: float) -> float:
    """Signed cube yaw error in [-45, 45) deg (radians), blind to the cube's 90 deg symmetry."""
    return wrap(yaw - target, QUARTER)


def quat_yaw(quat_wxyz: np.ndarray) -> float:
    """Rotation about world z of a (nearly upright) body's x axis."""
    w, x, y, z = quat_wxyz
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def quat_tilt(quat_wxyz: np.ndarray) -> float:
    """Angle between a body's z axis and world z, radians."""
    w, x, y, _ = quat_wxyz
    cos_tilt = 1 - 2 * (x * x + y * y)
    return math.acos(max(-1.0, min(1.0, cos_tilt)))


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
