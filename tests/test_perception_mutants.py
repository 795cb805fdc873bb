"""sim.perception at its boundaries (issue 14's surviving mutants): exact ties of the SPEC §3
thresholds, the support rule, the anchor's lowest layer, the frame's value semantics.

Every pose is set by teleport and read without stepping, so it is exactly as set. Where a test
needs an exact tie it builds one from arithmetic that is exact in binary floating point
(powers of two, Sterbenz subtraction), and says so; the margins are asserted, not assumed.
"""

from __future__ import annotations

import math
from decimal import Decimal

import mujoco
import numpy as np
import pytest

from sim.errors import PerceptionError
from sim.layout import BLOCK_EDGE, TABLE_Z
from sim.perception import (
    MOVING_SPEED,
    POSITION_TOL,
    SUPPORT_GAP,
    LatticeFrame,
    anchor_frame,
    perceive,
    read_block,
)
from sim.world import World

UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])
"""The identity orientation: its rotation matrix is exact, so a block's reach is its half edge."""


@pytest.fixture(scope="module")
def world() -> World:
    return World.load()


def _half(world: World) -> float:
    return world.block_edge("cube_h0") / 2.0


def _set_linear_velocity(world: World, block_id: str, velocity: np.ndarray) -> None:
    """Give a teleported block a linear velocity (no angular one), read as it is set."""
    joint = world.model.body_jntadr[world.body_id(block_id)]
    dof = int(world.model.jnt_dofadr[joint])
    world.data.qvel[dof : dof + 3] = velocity
    world.data.qvel[dof + 3 : dof + 6] = 0.0


def _quat_about(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle / 2.0)], math.sin(angle / 2.0) * axis])


def _reach(world: World, quat: np.ndarray) -> float:
    """Half the vertical extent of a cube in this orientation: half edge x sum |R[2, :]|."""
    w, x, y, z = np.asarray(quat) / np.linalg.norm(quat)
    row = np.array([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)])
    return _half(world) * float(np.abs(row).sum())


# --- the thresholds of SPEC §3 at exact ties ---------------------------------------------


def test_centre_exactly_0_2_edge_off_maps_to_the_cell(world: World) -> None:
    """'Within 0.2 edge' includes 0.2 edge. A lattice of pitch 1/16 m makes the offset exact:
    the centre is fl(0.2)/16 m off along y, the frame is unturned, and dividing by and
    multiplying with a power of two loses nothing."""
    world.reset(0)
    edge = 0.0625
    half = _half(world)
    frame = LatticeFrame((0.5, 0.0, half), 0.0, edge=edge)
    tie = POSITION_TOL * edge
    assert tie == 0.2 / 16.0  # exact: the tolerance is fl(0.2) scaled by a power of two
    world.set_block_pose("cube_h0", np.array([0.5, tie, half]), UPRIGHT)
    reading = read_block(world, "cube_h0", frame)
    assert reading.offset_m == tie
    assert (reading.cell, reading.fault) == ((0, 0, 0), None)
    beyond = float(np.nextafter(tie, 1.0))
    world.set_block_pose("cube_h0", np.array([0.5, beyond, half]), UPRIGHT)
    reading = read_block(world, "cube_h0", frame)
    assert reading.offset_m == beyond > tie
    assert (reading.cell, reading.fault) == (None, "off-lattice")


def test_a_block_exactly_at_the_resting_speed_is_resting(world: World) -> None:
    """'Moving' is faster than MOVING_SPEED: |v| + |w| * half diagonal, here |v| alone, which
    sqrt(v * v) reproduces exactly. At that speed the block maps and anchors a lattice."""
    world.reset(0)
    half = _half(world)
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    world.set_block_pose("cube_h0", np.array([0.5, 0.0, half]), UPRIGHT)
    _set_linear_velocity(world, "cube_h0", np.array([MOVING_SPEED, 0.0, 0.0]))
    reading = read_block(world, "cube_h0", frame)
    assert reading.speed == MOVING_SPEED
    assert (reading.cell, reading.fault) == ((0, 0, 0), None)
    anchor = anchor_frame(world, np.array([0.5, 0.0]))
    assert anchor.origin[:2] == (0.5, 0.0)
    _set_linear_velocity(world, "cube_h0", np.array([np.nextafter(MOVING_SPEED, 1.0), 0.0, 0.0]))
    reading = read_block(world, "cube_h0", frame)
    assert reading.speed > MOVING_SPEED
    assert (reading.cell, reading.fault) == (None, "moving")
    with pytest.raises(PerceptionError, match="^no resting block off the supply areas"):
        anchor_frame(world, np.array([0.5, 0.0]))


def test_reading_names_the_block_and_its_yaw(world: World) -> None:
    """A reading carries its block's id and its world yaw (about its vertical axis)."""
    world.reset(0)
    yaw = 0.3
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    world.set_block_pose(
        "cube_h2", np.array([0.55, 0.05, _half(world)]), _quat_about([0, 0, 1], yaw)
    )
    reading = perceive(world, frame).readings["cube_h2"]
    assert reading.block_id == "cube_h2"
    assert reading.yaw == pytest.approx(yaw, abs=1e-12)
    assert reading.fault == "off-lattice"  # 0.3 rad = 17.2 degrees off the frame's yaw


def test_a_centre_at_the_table_top_is_not_outside_the_workspace(world: World) -> None:
    """Outside means off the structure bounds or with its centre below the table top; a centre
    exactly at the top (a cube half sunk, which only a teleport makes) is half an edge off
    the lowest lattice layer."""
    world.reset(0)
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    world.set_block_pose("cube_h0", np.array([0.5, 0.0, TABLE_Z]), UPRIGHT)
    reading = read_block(world, "cube_h0", frame)
    assert reading.offset_m == pytest.approx(BLOCK_EDGE / 2.0)
    assert reading.fault == "off-lattice"
    world.set_block_pose("cube_h0", np.array([0.5, 0.0, TABLE_Z - 1e-6]), UPRIGHT)
    assert read_block(world, "cube_h0", frame).fault == "outside-workspace"


# --- support by geometry -----------------------------------------------------------------


def test_a_block_with_nothing_under_it_one_layer_up_is_floating(world: World) -> None:
    """A cube whose lowest point is a whole edge above the table, with no block below it."""
    world.reset(0)
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    pos, _ = frame.cell_to_world((0, 0, 1))
    world.set_block_pose("cube_h0", pos, UPRIGHT)
    seen = perceive(world, frame)
    assert seen.faults == {"cube_h0": "floating"}
    assert seen.cells == {}


def test_a_block_on_a_block_later_in_the_id_order_is_supported(world: World) -> None:
    """Support is looked for among every other block, not only those before it in id order."""
    world.reset(0)
    half = _half(world)
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    assert world.block_ids().index("cube_h0") < world.block_ids().index("cube_h1")
    world.set_block_pose("cube_h1", np.array([0.5, 0.0, half]), UPRIGHT)
    world.set_block_pose("cube_h0", np.array([0.5, 0.0, 3.0 * half + 5e-4]), UPRIGHT)
    seen = perceive(world, frame)
    assert seen.faults == {}
    assert seen.cells == {"cube_h1": (0, 0, 0), "cube_h0": (0, 0, 1)}


def test_support_needs_overlapping_footprints(world: World) -> None:
    """A cube whose centre is one box edge beside the one below shares only a line with it
    (its bottom at that cube's top): floating. One millimetre closer, the footprints overlap.
    The distance is exact: the lower cube at y = 0, the upper one at y = -edge."""
    world.reset(0)
    half = _half(world)
    edge = world.block_edge("cube_h0")
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    world.set_block_pose("cube_h0", np.array([0.5, 0.0, half]), UPRIGHT)
    assert np.linalg.norm(np.array([0.0, 0.0 - (-edge)])) == edge
    world.set_block_pose("cube_h1", np.array([0.5, -edge, 3.0 * half]), UPRIGHT)
    seen = perceive(world, frame)
    assert seen.faults == {"cube_h1": "floating"}
    world.set_block_pose("cube_h1", np.array([0.5, -(edge - 1e-3), 3.0 * half]), UPRIGHT)
    seen = perceive(world, frame)
    assert seen.faults == {}
    assert seen.cells == {"cube_h0": (0, 0, 0), "cube_h1": (0, -1, 1)}


TINY_HALF = 2.0**-10
"""Half edge of the cubes of the tiny scene: a power of two, so that heights add exactly."""


@pytest.fixture(scope="module")
def tiny_world() -> World:
    """Three 1.95 mm cubes (edge 2^-9 m) and the two supply sites, nothing else: with cubes
    this small, a lowest point exactly SUPPORT_GAP above a top is a float that exists."""
    cubes = "".join(
        f'<body name="{name}" pos="{x} {y} {TINY_HALF}"><freejoint/>'
        f'<geom name="{name}" type="box" size="{TINY_HALF} {TINY_HALF} {TINY_HALF}"/></body>'
        for name, x, y in (("cube_h0", 0.3, 0.35), ("cube_h1", 0.4, 0.35), ("cube_r0", 0.5, -0.35))
    )
    xml = (
        "<mujoco><worldbody>"
        '<site name="supply_human" type="box" pos="0.5 0.35 0.0005" size="0.24 0.045 0.0005"/>'
        '<site name="supply_robot" type="box" pos="0.5 -0.35 0.0005" size="0.24 0.045 0.0005"/>'
        f"{cubes}</worldbody></mujoco>"
    )
    world = World(mujoco.MjModel.from_xml_string(xml))
    assert world.block_edge("cube_h0") == 2.0 * TINY_HALF
    return world


def _park_tiny(world: World) -> None:
    for i, name in enumerate(("cube_h0", "cube_h1")):
        world.set_block_pose(name, np.array([0.3 + 0.1 * i, 0.35, TINY_HALF]), UPRIGHT)


def test_a_lowest_point_exactly_the_support_gap_above_the_table_rests(tiny_world: World) -> None:
    """Within SUPPORT_GAP of the table includes SUPPORT_GAP; a hair more is floating. (Its
    centre, 3 mm over a 2 mm lattice, is off that lattice.)"""
    _park_tiny(tiny_world)
    frame = LatticeFrame((0.5, 0.0, TINY_HALF), 0.0, edge=2.0 * TINY_HALF)
    z = (TABLE_Z + SUPPORT_GAP) + TINY_HALF
    assert z - TINY_HALF == TABLE_Z + SUPPORT_GAP  # the tie is exact
    tiny_world.set_block_pose("cube_h0", np.array([0.5, 0.0, z]), UPRIGHT)
    assert read_block(tiny_world, "cube_h0", frame).fault == "off-lattice"
    above = float(np.nextafter(z, 1.0))
    assert above - TINY_HALF > TABLE_Z + SUPPORT_GAP
    tiny_world.set_block_pose("cube_h0", np.array([0.5, 0.0, above]), UPRIGHT)
    assert read_block(tiny_world, "cube_h0", frame).fault == "floating"


def test_a_lowest_point_exactly_the_support_gap_above_a_top_rests(tiny_world: World) -> None:
    """The same tie against the top of the cube below (which rests on the table)."""
    _park_tiny(tiny_world)
    frame = LatticeFrame((0.5, 0.0, TINY_HALF), 0.0, edge=2.0 * TINY_HALF)
    tiny_world.set_block_pose("cube_h1", np.array([0.5, 0.0, TINY_HALF]), UPRIGHT)
    top = TINY_HALF + TINY_HALF
    z = (top + SUPPORT_GAP) + TINY_HALF
    assert (z - TINY_HALF) - top == SUPPORT_GAP  # the tie is exact
    assert z - TINY_HALF > TABLE_Z + SUPPORT_GAP  # and the table is out of reach
    tiny_world.set_block_pose("cube_h0", np.array([0.5, 0.0, z]), UPRIGHT)
    seen = perceive(tiny_world, frame)
    assert seen.faults == {"cube_h0": "off-lattice"}
    assert seen.cells == {"cube_h1": (0, 0, 0)}
    above = float(np.nextafter(z, 1.0))
    assert (above - TINY_HALF) - top > SUPPORT_GAP
    tiny_world.set_block_pose("cube_h0", np.array([0.5, 0.0, above]), UPRIGHT)
    assert perceive(tiny_world, frame).faults == {"cube_h0": "floating"}


# --- the anchor --------------------------------------------------------------------------


def test_anchor_is_in_the_lowest_layer_even_when_a_block_above_is_nearer(world: World) -> None:
    """A column whose upper cube sits 4 mm nearer to `near`: the anchor is the lower cube.
    Both cubes float 1 mm and 0.5 mm over their supports (within the support gap), so the
    lowest centre is above half an edge."""
    world.reset(0)
    half = _half(world)
    lower_z = half + 1e-3
    world.set_block_pose("cube_h1", np.array([0.5, 0.0, lower_z]), UPRIGHT)
    world.set_block_pose("cube_h0", np.array([0.504, 0.0, lower_z + 2 * half + 5e-4]), UPRIGHT)
    anchor = anchor_frame(world, np.array([0.51, 0.0]))
    assert anchor.origin == pytest.approx((0.5, 0.0, TABLE_Z + BLOCK_EDGE / 2.0), abs=1e-12)
    assert anchor.yaw == 0.0


def test_a_cube_standing_on_a_corner_is_in_the_lowest_layer(world: World) -> None:
    """A cube on its corner touches the table; its centre is h(sqrt 3 - 1) = 18.2 mm above
    an upright cube's, inside the half-edge band (25 mm). Nearest to `near`, it anchors."""
    world.reset(0)
    half = _half(world)
    corner_down = _quat_about([1.0, -1.0, 0.0], math.acos(1.0 / math.sqrt(3.0)))
    assert _reach(world, corner_down) == pytest.approx(half * math.sqrt(3.0))
    world.set_block_pose("cube_h0", np.array([0.5, 0.0, half]), UPRIGHT)
    world.set_block_pose("cube_h1", np.array([0.6, 0.0, half * math.sqrt(3.0) + 1e-4]), corner_down)
    assert half * (math.sqrt(3.0) - 1.0) + 1e-4 == pytest.approx(0.01833, abs=1e-5)
    anchor = anchor_frame(world, np.array([0.6, 0.0]))
    assert anchor.origin[:2] == (0.6, 0.0)


def test_the_lowest_layer_is_closed_at_half_an_edge(world: World) -> None:
    """sim.perception's lowest layer is the band [lowest, lowest + edge / 2]. A cube balanced
    on an edge (45 degrees about x) beside an upright one, with a lattice edge chosen so that
    its centre is exactly at the band's top: in (it anchors); with the band one float lower:
    out. lowest + (z - lowest) is exact (Sterbenz), and so is halving twice that."""
    world.reset(0)
    half = _half(world)
    on_edge = _quat_about([1.0, 0.0, 0.0], math.pi / 4.0)
    z = _reach(world, on_edge) + 1e-4
    world.set_block_pose("cube_h0", np.array([0.5, 0.0, half]), UPRIGHT)
    world.set_block_pose("cube_h1", np.array([0.6, 0.0, z]), on_edge)
    edge = 2.0 * (z - half)
    assert half + edge / 2.0 == z
    anchor = anchor_frame(world, np.array([0.6, 0.0]), edge=edge)
    assert anchor.origin[:2] == (0.6, 0.0)
    assert (anchor.edge, anchor.origin[2]) == (edge, TABLE_Z + edge / 2.0)
    narrower = 2.0 * (float(np.nextafter(z, 0.0)) - half)
    assert half + narrower / 2.0 < z
    assert anchor_frame(world, np.array([0.6, 0.0]), edge=narrower).origin[:2] == (0.5, 0.0)


def test_anchor_skips_moving_blocks_and_blocks_outside_the_bounds(world: World) -> None:
    """Nearest to `near`, a cube sliding on the table, then a resting one beyond the structure
    bounds (x > 0.8): neither anchors; the resting cube inside does."""
    world.reset(0)
    half = _half(world)
    world.set_block_pose("cube_h0", np.array([0.5, 0.0, half]), UPRIGHT)
    world.set_block_pose("cube_h1", np.array([0.7, 0.0, half]), UPRIGHT)
    _set_linear_velocity(world, "cube_h1", np.array([0.1, 0.0, 0.0]))
    assert anchor_frame(world, np.array([0.7, 0.0])).origin[:2] == (0.5, 0.0)
    world.set_block_pose("cube_h1", np.array([0.85, 0.0, half]), UPRIGHT)
    assert not world.on_supply("cube_h1")
    assert anchor_frame(world, np.array([0.85, 0.0])).origin[:2] == (0.5, 0.0)


def test_near_is_read_as_numbers(world: World) -> None:
    """`near` is converted to floats: an array of exact decimals works like the floats."""
    world.reset(0)
    world.set_block_pose("cube_h0", np.array([0.45, 0.0, _half(world)]), UPRIGHT)
    world.set_block_pose("cube_h1", np.array([0.6, 0.0, _half(world)]), UPRIGHT)
    near = np.array([Decimal("0.58"), Decimal("0.01")], dtype=object)
    assert anchor_frame(world, near).origin[:2] == (0.6, 0.0)


def test_anchor_frame_keeps_the_edge_asked_for(world: World) -> None:
    world.reset(0)
    world.set_block_pose("cube_h0", np.array([0.5, 0.1, _half(world)]), UPRIGHT)
    frame = anchor_frame(world, np.array([0.5, 0.1]), edge=0.06)
    assert frame.edge == 0.06
    assert frame.origin == pytest.approx((0.5, 0.1, TABLE_Z + 0.03), abs=1e-12)


# --- error messages ----------------------------------------------------------------------


def test_perception_errors_say_what_is_wrong(world: World) -> None:
    world.reset(0)
    with pytest.raises(PerceptionError, match="^no resting block off the supply areas"):
        anchor_frame(world, np.array([0.5, 0.0]))
    half = _half(world)
    world.set_block_pose("cube_h0", np.array([0.475, 0.0, half]), UPRIGHT)
    with pytest.raises(PerceptionError, match="^perceive needs a frame or `near`"):
        perceive(world)
    # a 20 cm lattice: two cubes 2.5 cm either side of one lattice point are both within
    # 0.2 edge (4 cm) of it
    world.set_block_pose("cube_h1", np.array([0.525, 0.0, half]), UPRIGHT)
    coarse = LatticeFrame((0.5, 0.0, half), 0.0, edge=0.2)
    with pytest.raises(PerceptionError, match="^two blocks map to one cell: .*cube_h0"):
        perceive(world, coarse)


# --- the lattice frame as a value --------------------------------------------------------


def test_frame_stores_its_origin_and_yaw_as_floats() -> None:
    """An origin given as an array or a list is kept as a tuple of floats, a yaw as a float:
    frames are values (equal when their numbers are, hashable)."""
    frame = LatticeFrame(np.array([0.5, 0.0, 0.025]), np.array(0.3))
    assert type(frame.origin) is tuple and all(type(v) is float for v in frame.origin)
    assert frame.origin == (0.5, 0.0, 0.025)
    assert type(frame.yaw) is float and frame.yaw == 0.3
    same = LatticeFrame([0.5, 0.0, 0.025], 0.3)
    assert frame == same and hash(frame) == hash(same)


@pytest.mark.parametrize("origin", [(0.5, 0.0), (0.5, 0.0, 0.025, 1.0)])
def test_frame_rejects_an_origin_that_is_not_three_numbers(origin: tuple[float, ...]) -> None:
    with pytest.raises(ValueError):
        LatticeFrame(origin, 0.0)


def test_frame_edge_error_names_the_value() -> None:
    with pytest.raises(ValueError, match=r"^lattice edge must be positive, got -0\.05$"):
        LatticeFrame((0.0, 0.0, 0.0), 0.0, edge=-0.05)


def test_frame_on_the_table_with_another_edge() -> None:
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0, edge=0.06)
    assert frame.edge == 0.06
    pos, _ = frame.cell_to_world((1, 0, 1))
    assert pos == pytest.approx([0.56, 0.0, TABLE_Z + 0.09], abs=1e-12)


def test_frame_maps_are_float64_for_any_numeric_input() -> None:
    """Cells are Python ints of any size, positions arrays of any float width: the frame's
    maps compute in float64 all the same."""
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    pos, _ = frame.cell_to_world((2**64, 0, 0))
    assert pos.dtype == np.float64
    assert pos[0] == pytest.approx(2.0**64 * BLOCK_EDGE)
    local = frame.to_local(np.array([0.55, 0.0, 0.025], dtype=np.longdouble))
    assert local.dtype == np.float64
    assert local == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)
