"""Where the robot should set a cube down next to imperfect neighbours.

The target cell is a point of the anchor's lattice (the perceived frame). The human's blocks
sit millimetres off their lattice points; a cube set down exactly on its lattice point beside
a neighbour that sits 2-4 mm into its cell would shove that neighbour. So along each lattice
axis, the cube's centre is kept between its same-layer face neighbours as they actually are,
with `clearance` to each, and as near its lattice point as that allows; on top of a block it
rests at that block's actual top. The correction is bounded, so a target never leaves its
cell's lattice tolerance (SPEC §3: 0.2 edge).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ppbr.blocks import Cell
from sim.errors import PerceptionError
from sim.perception import POSITION_TOL, BlockReading, Perception

CUBE_EDGE: float = 0.0498  # the scene's cube boxes (assets/scene.xml: 0.2 mm under the pitch)
# Gap kept to each touching neighbour: the robot's placements land within 0.3 mm (median)
# of their targets, so 0.5 mm keeps a typical placement off a neighbour it is set beside.
CLEARANCE: float = 5e-4
# The most a target moves off its lattice point (in the table plane, in edges): 8 mm, so that
# the placed cube stays inside its cell for perception (SPEC §3: 0.2 edge = 10 mm) with 2 mm
# left for the placement's own error.
MAX_SHIFT_FRACTION: float = POSITION_TOL - 0.04


@dataclass(frozen=True)
class RobotTarget:
    """A corrected place pose for a lattice cell."""

    pos: np.ndarray  # world position of the cube's centre (m)
    yaw: float  # world yaw (rad), the lattice's
    lattice_pos: np.ndarray  # the cell's lattice point (m)
    shift: np.ndarray  # pos - lattice_pos (m)
    squeezed: bool  # the neighbours leave less than the cube plus clearances: centred
    clamped: bool  # the correction hit the MAX_SHIFT_FRACTION bound: the cube will touch a
    # neighbour (the caller may rather abstain)


def robot_target(
    perception: Perception,
    cell: Cell,
    cube_edge: float = CUBE_EDGE,
    clearance: float = CLEARANCE,
) -> RobotTarget:
    """The world pose to place a cube at `cell` of the perceived structure's frame, corrected
    by where its touching neighbours actually are (see the module's docstring)."""
    frame = perception.frame
    if frame is None:
        raise PerceptionError("no perceived frame: place the first block at a lattice point")
    lattice_pos, yaw = frame.cell_to_world(cell)
    c, s = np.cos(frame.yaw), np.sin(frame.yaw)
    axes = np.array([[c, s, 0.0], [-s, c, 0.0]])  # the lattice's x and y in the world
    half = cube_edge / 2.0
    by_cell = {r.cell: r for r in perception.readings.values() if r.cell is not None}
    local = np.zeros(2)  # the centre's shift along the lattice axes
    squeezed = False
    for axis in range(2):
        lo, hi = -np.inf, np.inf  # allowed shift along this axis
        for sign in (-1, 1):
            step = [0, 0, 0]
            step[axis] = sign
            neighbour = by_cell.get((cell[0] + step[0], cell[1] + step[1], cell[2]))
            if neighbour is None:
                continue
            reach = _support(neighbour, axes[axis], half)
            face = float(axes[axis] @ (neighbour.pos - lattice_pos)) - sign * reach
            if sign > 0:
                hi = min(hi, face - half - clearance)
            else:
                lo = max(lo, face + half + clearance)
        if lo > hi:
            local[axis] = 0.5 * (lo + hi)
            squeezed = True
        else:
            local[axis] = float(np.clip(0.0, lo, hi))
    limit = MAX_SHIFT_FRACTION * frame.edge
    norm = float(np.linalg.norm(local))
    clamped = norm > limit
    if clamped:
        local *= limit / norm
    pos = lattice_pos + local @ axes
    below = by_cell.get((cell[0], cell[1], cell[2] - 1))
    if below is not None:
        pos[2] = below.pos[2] + _support(below, np.array([0.0, 0.0, 1.0]), half) + half
    return RobotTarget(pos=pos, yaw=yaw, lattice_pos=lattice_pos, shift=pos - lattice_pos,
                       squeezed=squeezed, clamped=clamped)


def _support(reading: BlockReading, direction: np.ndarray, half: float) -> float:
    """A bound on how far a cube reaches from its centre along a unit direction: turned by its
    yaw in the table plane, and tilted by up to its tilt (a tilt t grows any reach by at most
    cos t + sin t)."""
    tilt = np.radians(reading.tilt_deg)
    grow = float(np.cos(tilt) + np.sin(tilt))
    if abs(direction[2]) > 0.99:
        return half * grow
    angle = reading.yaw - float(np.arctan2(direction[1], direction[0]))
    return half * float(abs(np.cos(angle)) + abs(np.sin(angle))) * grow
