"""Angles of cubes: yaw modulo the cube's symmetry, tilt from resting on a face, "toppled".

One definition for perception, the hand and the planner (SPEC §3): a cube looks the same on
each face, so "upright" means resting on any face. Tilt is the angle between world z and the
cube axis nearest to it; yaw is read about that axis and matters only modulo 90°.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

QUARTER: float = math.pi / 2
TOPPLED_TILT_DEG: float = 10.0
"""A cube tilted further than this from resting on any face is toppled (SPEC §3)."""


def wrap(angle: float, period: float = 2 * math.pi) -> float:
    """The angle in [-period/2, period/2)."""
    return (angle + period / 2) % period - period / 2


def fold_quarter(angle: float) -> float:
    """An angle folded modulo 90° into [-45°, 45°) (radians): a cube's yaw difference."""
    return float(wrap(angle, QUARTER))


def yaw_quat(yaw: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation by yaw about world z."""
    return np.array([np.cos(yaw / 2.0), 0.0, 0.0, np.sin(yaw / 2.0)])


def upright(quat_wxyz: np.ndarray) -> tuple[float, float]:
    """Tilt of a cube from resting on a face (degrees) and its yaw about that face's normal."""
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat_wxyz, dtype=float))
    rot = mat.reshape(3, 3)
    up_axis = int(np.argmax(np.abs(rot[2])))
    tilt = float(np.degrees(np.arccos(min(1.0, abs(rot[2, up_axis])))))
    side = rot[:, (up_axis + 1) % 3]
    return tilt, float(np.arctan2(side[1], side[0]))


def cube_yaw(quat_wxyz: np.ndarray) -> float:
    """A cube's yaw about its most vertical axis (radians)."""
    return upright(quat_wxyz)[1]


def toppled(quat_wxyz: np.ndarray) -> bool:
    """Whether a cube's tilt from the nearest face-down orientation exceeds 10°."""
    return upright(quat_wxyz)[0] > TOPPLED_TILT_DEG
