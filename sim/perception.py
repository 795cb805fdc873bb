"""The perception shim of SPEC §3: physical block poses -> lattice cells -> canonical state.

A block that is off its supply area and resting belongs to the structure. It maps to a cell
of the anchor's lattice frame if its centre is within 0.2 edge of a lattice point, its yaw is
within 10° of the frame's (mod 90°) and its tilt within 10° of upright. Any other block off
its supply area is reported by id with one fault, never rounded onto the lattice:
`outside-workspace`, `moving`, `floating`, `toppled`, `off-lattice` (checked in this order).

"Upright" and "toppled" are `sim.angles`'s, shared with the hand and the planner.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from ppbr.blocks import Cell, canonical
from sim.angles import TOPPLED_TILT_DEG, fold_quarter, upright
from sim.errors import PerceptionError
from sim.layout import BLOCK_EDGE, STRUCTURE_BOUNDS, TABLE_Z
from sim.world import World

POSITION_TOL = 0.2
"""A centre maps to a lattice point within this fraction of the edge (SPEC §3)."""
YAW_TOL_DEG = 10.0
"""A yaw within this of the frame's (mod 90°) maps to the lattice (SPEC §3)."""
MOVING_SPEED = 5e-3
"""A block whose fastest point moves faster than this (m/s) is not resting."""
SUPPORT_GAP = 3e-3
"""A block's lowest point must be within this (m) of the table or of a block's top below."""


@dataclass(frozen=True)
class LatticeFrame:
    """A lattice of cubic cells: cell (0, 0, 0) is centred at `origin`, axes turned by `yaw`."""

    origin: tuple[float, float, float]
    yaw: float
    edge: float = BLOCK_EDGE

    def __post_init__(self) -> None:
        origin = tuple(float(v) for v in np.asarray(self.origin, dtype=float).reshape(3))
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "yaw", float(self.yaw))
        if not self.edge > 0.0:
            raise ValueError(f"lattice edge must be positive, got {self.edge}")

    @classmethod
    def on_table(cls, x: float, y: float, yaw: float, edge: float = BLOCK_EDGE) -> LatticeFrame:
        """The frame whose cell (0, 0, 0) rests on the table at (x, y)."""
        return cls((x, y, TABLE_Z + edge / 2.0), yaw, edge)

    def _rotation(self) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def cell_to_world(self, cell: Cell) -> tuple[np.ndarray, float]:
        """World position of a cell's centre, and the yaw a block there should have."""
        local = np.asarray(cell, dtype=float) * self.edge
        return np.asarray(self.origin) + self._rotation() @ local, self.yaw

    def to_local(self, pos: np.ndarray) -> np.ndarray:
        """World position -> continuous lattice coordinates (in edges)."""
        return self._rotation().T @ (np.asarray(pos, dtype=float) - self.origin) / self.edge

    def world_to_cell(self, pos: np.ndarray) -> tuple[Cell, float]:
        """The nearest lattice point to a world position, and the distance to it (metres)."""
        local = self.to_local(pos)
        nearest = np.round(local)
        cell = (int(nearest[0]), int(nearest[1]), int(nearest[2]))
        return cell, float(np.linalg.norm(local - nearest) * self.edge)

    def yaw_offset(self, yaw: float) -> float:
        """A yaw relative to the frame's, folded modulo 90° into [-45°, 45°) (radians)."""
        return fold_quarter(yaw - self.yaw)


@dataclass(frozen=True)
class BlockReading:
    """What perception saw of one block off its supply area."""

    block_id: str
    pos: np.ndarray
    yaw: float
    """Yaw about the cube's most vertical axis (radians, world frame)."""
    tilt_deg: float
    speed: float
    offset_m: float
    """Distance of the centre from the nearest lattice point."""
    yaw_offset_deg: float
    """Yaw relative to the frame, modulo 90°."""
    cell: Cell | None
    fault: str | None


@dataclass(frozen=True)
class Perception:
    """Cells of the blocks that map to the lattice, faults of those that do not, the state."""

    frame: LatticeFrame | None
    cells: dict[str, Cell] = field(default_factory=dict)
    faults: dict[str, str] = field(default_factory=dict)
    state: tuple[Cell, ...] = ()
    readings: dict[str, BlockReading] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Whether every block off its supply area maps to a cell."""
        return not self.faults

    @property
    def structure(self) -> frozenset[Cell]:
        """The occupied cells in the frame's own coordinates (not canonicalised)."""
        return frozenset(self.cells.values())


def _vertical_extent(world: World, block_id: str) -> tuple[float, float]:
    """Lowest and highest z of a block's box."""
    pos, quat = world.block_pose(block_id)
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat)
    half = world.block_edge(block_id) / 2.0
    reach = half * float(np.sum(np.abs(mat.reshape(3, 3)[2])))
    return pos[2] - reach, pos[2] + reach


def _supported(world: World, block_id: str) -> bool:
    """Whether a block rests on the table or on top of another block (by geometry)."""
    bottom, _ = _vertical_extent(world, block_id)
    if bottom <= TABLE_Z + SUPPORT_GAP:
        return True
    pos, _ = world.block_pose(block_id)
    for other in world.block_ids():
        if other == block_id:
            continue
        other_pos, _ = world.block_pose(other)
        if np.linalg.norm(other_pos[:2] - pos[:2]) >= world.block_edge(other):
            continue
        _, top = _vertical_extent(world, other)
        if abs(top - bottom) <= SUPPORT_GAP:
            return True
    return False


def _candidates(world: World) -> list[str]:
    """Blocks off their supply area."""
    return [b for b in world.block_ids() if not world.on_supply(b)]


def _outside(pos: np.ndarray) -> bool:
    return not STRUCTURE_BOUNDS.contains(pos) or pos[2] < TABLE_Z


def anchor_frame(world: World, near: np.ndarray, edge: float = BLOCK_EDGE) -> LatticeFrame:
    """The anchor's lattice frame: the lowest resting structure block nearest to `near`.

    `near` is where the first block of the structure was placed (world x, y[, z]). The frame
    sits on the table under the anchor's centre, turned by the anchor's yaw modulo 90°.
    """
    resting = [
        b
        for b in _candidates(world)
        if not _outside(world.block_pose(b)[0])
        and world.block_speed(b) <= MOVING_SPEED
        and _supported(world, b)
    ]
    if not resting:
        raise PerceptionError("no resting block off the supply areas to anchor a lattice to")
    lowest = min(world.block_pose(b)[0][2] for b in resting)
    layer = [b for b in resting if world.block_pose(b)[0][2] <= lowest + edge / 2.0]
    target = np.asarray(near, dtype=float)[:2]
    anchor = min(layer, key=lambda b: float(np.linalg.norm(world.block_pose(b)[0][:2] - target)))
    pos, quat = world.block_pose(anchor)
    _, yaw = upright(quat)
    return LatticeFrame.on_table(pos[0], pos[1], fold_quarter(yaw), edge)


def read_block(world: World, block_id: str, frame: LatticeFrame) -> BlockReading:
    """Classify one block against a lattice frame (the block need not be off its supply)."""
    pos, quat = world.block_pose(block_id)
    tilt, yaw = upright(quat)
    speed = world.block_speed(block_id)
    cell, offset = frame.world_to_cell(pos)
    yaw_offset = np.degrees(frame.yaw_offset(yaw))
    fault: str | None
    if _outside(pos):
        fault = "outside-workspace"
    elif speed > MOVING_SPEED:
        fault = "moving"
    elif not _supported(world, block_id):
        fault = "floating"
    elif tilt > TOPPLED_TILT_DEG:
        fault = "toppled"
    elif offset > POSITION_TOL * frame.edge or abs(yaw_offset) > YAW_TOL_DEG or cell[2] < 0:
        fault = "off-lattice"
    else:
        fault = None
    return BlockReading(
        block_id=block_id,
        pos=pos,
        yaw=yaw,
        tilt_deg=tilt,
        speed=speed,
        offset_m=offset,
        yaw_offset_deg=float(yaw_offset),
        cell=cell if fault is None else None,
        fault=fault,
    )


def perceive(
    world: World, frame: LatticeFrame | None = None, *, near: np.ndarray | None = None
) -> Perception:
    """Map every block off its supply area to a cell of `frame`, or report its fault.

    Without a frame, the anchor frame is found from `near` (see `anchor_frame`); with no
    block off the supply areas at all, the perception is empty and its frame is None.
    """
    blocks = _candidates(world)
    if frame is None:
        if not blocks:
            return Perception(frame=None)
        if near is None:
            raise PerceptionError("perceive needs a frame or `near`, the first block's place")
        frame = anchor_frame(world, near)
    readings = {b: read_block(world, b, frame) for b in blocks}
    cells = {b: r.cell for b, r in readings.items() if r.cell is not None}
    faults = {b: r.fault for b, r in readings.items() if r.fault is not None}
    if len(set(cells.values())) != len(cells):
        raise PerceptionError(f"two blocks map to one cell: {cells}")
    return Perception(
        frame=frame, cells=cells, faults=faults, state=canonical(cells.values()), readings=readings
    )
