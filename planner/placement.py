"""What a placement is asked and what it reports (settings, result), and the physical checks
it makes on the world: contacts of the cup, tilt of a held cube, who moved."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from planner.arm import ArmIndex
from sim.layout import BLOCK_EDGE
from sim.world import World


@dataclass(frozen=True)
class PlaceSettings:
    """Heights, speeds and tolerances of a placement (metres, seconds, radians)."""

    travel_clearance: float = 0.04  # held cube's bottom above the tallest block in transit
    release_gap: float = 0.0  # held cube's bottom above its support when let go
    # Held cube's bottom above its support while its pose is corrected: clear of the support,
    # so that the tool's moves are not held back by friction there (see _deliver).
    hover_gap: float = 0.002
    side_gap: float = 0.003  # distance kept from same-layer neighbours while lowering
    pregrasp_height: float = 0.06  # tool above the cube before descending on it
    corrections: int = 2  # measurements of the held cube just above the target
    correction_tolerance: float = 3e-4  # stop correcting below this position error
    move_speed: float = 0.25
    fine_speed: float = 0.05
    close_time: float = 0.3
    open_travel: float = 0.008  # each jaw opens by this much to let go
    slip_limit: float = 0.01  # held cube farther than this from where it was: grasp lost
    miss_limit: float = 0.2 * BLOCK_EDGE  # SPEC 3: farther than this, not on its cell
    miss_yaw: float = math.radians(10.0)
    park: bool = True  # return to the ready pose after each placement, clear of the human
    suction_time: float = 0.2  # the cup's adhesion ramps on (and off) over this long
    # The cup stops this far above the cube's top face to take it: inside the cup's 3 mm
    # contact gap (assets/suction.xml), so the adhesion has contacts to pull the cube up
    # through, without the tool pressing the cube into the table.
    cup_standoff: float = 5e-4
    suction_tilt: float = math.radians(3.0)  # held cube tilted more than this on the cup: lost


@dataclass(frozen=True)
class PlaceResult:
    """How one placement ended (errors measured after the blocks settled)."""

    block_id: str
    position_error: float  # metres, cube centre to target
    yaw_error: float  # radians, mod 90 deg
    others_moved: float  # metres, largest displacement of another block off its supply
    attempts: int


def cup_touches(world: World, idx: ArmIndex, block_id: str) -> bool:
    """Whether the cup has a contact with the cube (within its margin)."""
    body = world.body_id(block_id)
    geom_body = world.model.geom_bodyid
    for contact in world.data.contact[: world.data.ncon]:
        pair = (int(contact.geom1), int(contact.geom2))
        if idx.cup_geom in pair and body in (geom_body[pair[0]], geom_body[pair[1]]):
            return True
    return False


def tilt_on_tool(world: World, tool_rot: np.ndarray, block_id: str) -> float:
    """Angle between the tool's axis and the cube's axis nearest to it (radians)."""
    _, quat = world.block_pose(block_id)
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat)
    cosines = np.abs(mat.reshape(3, 3).T @ tool_rot[:, 2])
    return float(np.arccos(min(1.0, float(np.max(cosines)))))


def structure_poses(world: World, exclude: str) -> dict[str, np.ndarray]:
    return {b: world.block_pose(b)[0] for b in world.block_ids()
            if b != exclude and not world.on_supply(b)}


def moved_since(world: World, before: dict[str, np.ndarray]) -> float:
    moved = [float(np.linalg.norm(world.block_pose(b)[0] - p)) for b, p in before.items()]
    return max(moved, default=0.0)
