"""The scene's layout in the world frame (metres), without MuJoCo: the one definition of the
table, the build workspace and the cube edge, for the physics and the scenario files alike."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

TABLE_Z = 0.0
"""Height of the table's top surface (world frame, metres)."""
BLOCK_EDGE = 0.05
"""Lattice pitch and nominal cube edge (metres); the cubes' boxes are 0.2 mm smaller."""


@dataclass(frozen=True)
class Bounds:
    """An axis-aligned rectangle on the table (world x, y)."""

    x: tuple[float, float]
    y: tuple[float, float]

    def contains(self, point: np.ndarray) -> bool:
        """Whether the point's x, y lie inside (boundary included)."""
        return bool(self.x[0] <= point[0] <= self.x[1] and self.y[0] <= point[1] <= self.y[1])


WORKSPACE = Bounds(x=(0.35, 0.65), y=(-0.15, 0.15))
"""Where anchors (the first block of a structure) go."""
STRUCTURE_BOUNDS = Bounds(x=(0.20, 0.80), y=(-0.30, 0.30))
"""Where any block of a structure may be: the workspace plus three cells on every side."""
TABLE_BOUNDS = Bounds(x=(-0.30, 1.10), y=(-0.60, 0.60))

Gripper = Literal["jaws", "suction"]
"""The arm's end effectors: parallel jaws (friction grasp) or a vacuum cup (adhesion)."""
GRIPPERS: tuple[Gripper, ...] = get_args(Gripper)
