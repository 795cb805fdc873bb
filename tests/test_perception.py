"""sim.perception (SPEC §3): lattice frames, faults by block, invariance to the anchor pose."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ppbr.blocks import Cell, canonical
from sim.angles import fold_quarter, upright
from sim.errors import PerceptionError
from sim.hand import Hand
from sim.layout import BLOCK_EDGE, TABLE_Z, WORKSPACE
from sim.perception import BlockReading, LatticeFrame, anchor_frame, perceive
from sim.world import World

# The paper's states and goals (SPEC §2), in a gravity-buildable order.
STRUCTURES = {
    "PartialUp": [(0, 0, 0), (0, 0, 1)],
    "PartialSide": [(0, 0, 0), (1, 0, 0)],
    "T": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)],
    "L": [(0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 0)],
}


@pytest.fixture(scope="module")
def world() -> World:
    return World.load()


def _random_frame(rng: np.random.Generator) -> LatticeFrame:
    return LatticeFrame.on_table(
        rng.uniform(*WORKSPACE.x), rng.uniform(*WORKSPACE.y), rng.uniform(-np.pi, np.pi)
    )


def _build_by_teleport(world: World, frame: LatticeFrame, cells: list) -> dict[str, tuple]:
    """Put human cubes exactly on cells and let them settle (fast set-up for fault tests)."""
    world.reset(0)
    blocks = {}
    for i, cell in enumerate(cells):
        pos, yaw = frame.cell_to_world(cell)
        pos = pos + np.array([0.0, 0.0, 2e-4 * (cell[2] + 1)])  # just above: no overlap
        world.set_block_pose(f"cube_h{i}", pos, np.array([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]))
        blocks[f"cube_h{i}"] = cell
    assert world.settle(2.0).settled
    return blocks


# --- the lattice frame -------------------------------------------------------------------


def test_cell_world_round_trip() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        frame = _random_frame(rng)
        cell = tuple(int(v) for v in rng.integers(-4, 5, size=3))
        pos, yaw = frame.cell_to_world(cell)
        assert yaw == frame.yaw
        back, residual = frame.world_to_cell(pos)
        assert back == cell
        assert residual == pytest.approx(0.0, abs=1e-12)
        nudge = rng.normal(size=3)
        nudge *= 0.004 / np.linalg.norm(nudge)
        assert frame.world_to_cell(pos + nudge)[1] == pytest.approx(0.004)


def test_lattice_axes_follow_the_yaw() -> None:
    frame = LatticeFrame.on_table(0.5, 0.0, np.pi / 2)
    pos, _ = frame.cell_to_world((1, 0, 0))
    assert pos == pytest.approx([0.5, BLOCK_EDGE, TABLE_Z + BLOCK_EDGE / 2])
    pos, _ = frame.cell_to_world((0, 1, 2))
    assert pos == pytest.approx([0.5 - BLOCK_EDGE, 0.0, TABLE_Z + 2.5 * BLOCK_EDGE])


def test_yaw_is_folded_modulo_90_degrees() -> None:
    for angle in np.linspace(-7.0, 7.0, 57):
        folded = fold_quarter(angle)
        assert -np.pi / 4 <= folded < np.pi / 4
        quarters = (angle - folded) / (np.pi / 2)
        assert quarters == pytest.approx(round(quarters), abs=1e-9)


def test_upright_uses_the_cube_symmetry() -> None:
    on_side = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0])  # 90 deg about x
    tilt, _ = upright(on_side)
    assert tilt == pytest.approx(0.0, abs=1e-6)
    leaning = np.array([np.cos(np.radians(15)), 0.0, np.sin(np.radians(15)), 0.0])  # 30 deg
    tilt, _ = upright(leaning)
    assert tilt == pytest.approx(30.0)
    turned = np.array([np.cos(0.2), 0.0, 0.0, np.sin(0.2)])
    assert upright(turned)[1] == pytest.approx(0.4)


def test_frame_validates_edge() -> None:
    with pytest.raises(ValueError):
        LatticeFrame((0.0, 0.0, 0.0), 0.0, edge=0.0)


# --- the world -> symbols map -----------------------------------------------------------


def test_blocks_on_their_supply_are_not_perceived(world: World) -> None:
    world.reset(0)
    assert perceive(world, near=np.array([0.5, 0.0])) == perceive(world)
    empty = perceive(world, LatticeFrame.on_table(0.5, 0.0, 0.0))
    assert empty.cells == {} and empty.faults == {} and empty.state == ()
    with pytest.raises(PerceptionError):
        anchor_frame(world, np.array([0.5, 0.0]))


@pytest.mark.parametrize("seed", range(6))
def test_invariant_to_anchor_pose_and_yaw(world: World, seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    frame = _random_frame(rng)
    cells = STRUCTURES["T"] + [(0, 1, 0)]
    blocks = _build_by_teleport(world, frame, cells)
    seen = perceive(world, near=np.array(frame.origin))
    assert seen.ok, seen.faults
    assert seen.state == canonical(cells)
    assert seen.frame is not None
    assert seen.frame.origin[:2] == pytest.approx(frame.origin[:2], abs=1e-3)
    assert np.degrees(fold_quarter(seen.frame.yaw - frame.yaw)) == pytest.approx(0.0, abs=0.5)
    assert perceive(world, frame).cells == blocks


def test_anchor_is_the_lowest_block_nearest_the_first_placement(world: World) -> None:
    frame = LatticeFrame.on_table(0.5, 0.0, 0.3)
    _build_by_teleport(world, frame, [(0, 0, 0), (0, 0, 1), (3, 0, 0)])
    far, _ = frame.cell_to_world((3, 0, 0))
    anchor = anchor_frame(world, far)
    assert anchor.origin[:2] == pytest.approx(far[:2], abs=1e-3)
    near = anchor_frame(world, np.array(frame.origin) + np.array([0.0, 0.0, 0.05]))
    assert near.origin[:2] == pytest.approx(frame.origin[:2], abs=1e-3)


def test_toppled_block_leaning_on_a_column(world: World) -> None:
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    _build_by_teleport(world, frame, [(0, 0, 0), (0, 0, 1)])
    half = world.block_edge("cube_h2") / 2.0
    tilt = np.radians(25.0)
    quat = np.array([np.cos(tilt / 2), 0.0, -np.sin(tilt / 2), 0.0])
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    corners = half * signs @ mat.reshape(3, 3).T
    column_face = frame.origin[0] - half
    centre = np.array([column_face - corners[:, 0].max() - 5e-4, 0.0, -corners[:, 2].min() + 3e-4])
    world.set_block_pose("cube_h2", centre, quat)
    assert world.settle(3.0).settled
    seen = perceive(world, frame)
    assert seen.faults == {"cube_h2": "toppled"}
    assert seen.readings["cube_h2"].tilt_deg > 15.0
    assert seen.cells == {"cube_h0": (0, 0, 0), "cube_h1": (0, 0, 1)}
    assert seen.state == canonical([(0, 0, 0), (0, 0, 1)])


def test_block_1_5_cm_off_its_cell(world: World) -> None:
    frame = LatticeFrame.on_table(0.5, 0.0, 0.6)
    _build_by_teleport(world, frame, [(0, 0, 0)])
    pos, yaw = frame.cell_to_world((2, 0, 0))
    shifted = pos + 0.015 * np.array([np.cos(yaw), np.sin(yaw), 0.0])
    world.set_block_pose("cube_h1", shifted, np.array([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]))
    world.settle(1.0)
    seen = perceive(world, frame)
    assert seen.faults == {"cube_h1": "off-lattice"}
    assert seen.readings["cube_h1"].offset_m == pytest.approx(0.015, abs=1e-3)
    assert seen.cells == {"cube_h0": (0, 0, 0)}


def test_block_turned_off_the_lattice_yaw(world: World) -> None:
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    _build_by_teleport(world, frame, [(0, 0, 0)])
    pos, _ = frame.cell_to_world((0, 2, 0))
    turn = np.radians(20.0)
    world.set_block_pose("cube_h1", pos, np.array([np.cos(turn / 2), 0, 0, np.sin(turn / 2)]))
    world.settle(1.0)
    assert perceive(world, frame).faults == {"cube_h1": "off-lattice"}


def test_block_held_in_mid_air_is_floating(world: World) -> None:
    frame = LatticeFrame.on_table(0.5, 0.0, 0.2)
    _build_by_teleport(world, frame, [(0, 0, 0)])
    hand = Hand(world)
    hover, yaw = frame.cell_to_world((1, 0, 2))
    hand.carry("cube_h3", hover, yaw)
    world.step(100)
    seen = perceive(world, frame)
    assert seen.readings["cube_h3"].speed < 5e-3
    assert seen.faults == {"cube_h3": "floating"}
    assert seen.state == ((0, 0, 0),)
    hand.release()
    seen = perceive(world, frame)
    assert seen.ok and seen.cells["cube_h3"] == (1, 0, 0)


def test_falling_block_is_moving(world: World) -> None:
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    _build_by_teleport(world, frame, [(0, 0, 0)])
    world.set_block_pose("cube_h1", np.array([0.5, 0.1, 0.15]))
    world.step(40)
    assert perceive(world, frame).faults == {"cube_h1": "moving"}


def test_block_outside_the_workspace(world: World) -> None:
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    _build_by_teleport(world, frame, [(0, 0, 0)])
    world.set_block_pose("cube_r4", np.array([0.95, 0.0, TABLE_Z + 0.025]))
    world.settle(1.0)
    seen = perceive(world, frame)
    assert seen.faults == {"cube_r4": "outside-workspace"}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(STRUCTURES))
def test_structures_built_by_the_hand_map_to_their_state(world: World, name: str) -> None:
    cells = STRUCTURES[name]
    for seed in range(2):
        rng = np.random.default_rng([seed, len(name), ord(name[-1])])
        world.reset(seed, jitter_m=0.004, jitter_yaw_deg=5.0)
        hand = Hand(world)
        frame = _random_frame(rng)
        for cell in cells:
            hand.place_cell(frame, cell)
        seen = perceive(world, near=np.array(frame.origin))
        assert seen.ok, seen.faults
        assert seen.state == canonical(cells), (name, seed, frame)
        assert set(perceive(world, frame).cells.values()) == set(cells)


# --- the thresholds of SPEC §3, from both sides (no settling: the pose is exactly as set) ---

def _threshold_frame() -> LatticeFrame:
    """The frame of the threshold cases (built per call, not at import: a broken LatticeFrame
    must fail these tests, not the collection of the whole module)."""
    return LatticeFrame.on_table(0.5, 0.0, 0.6)


def _read_one(
    world: World, offset_m: float, yaw_deg: float, tilt_deg: float
) -> tuple[Cell | None, str | None, BlockReading]:
    """cube_h0 at cell (1, 0, 0) of the frame, shifted along the frame's x, turned by yaw_deg
    about z relative to the frame, tilted by tilt_deg about its own x, its lowest corner 0.1 mm
    above the table; returns (cell, fault, reading)."""
    world.reset(0)
    pos, yaw = _threshold_frame().cell_to_world((1, 0, 0))
    pos = pos + offset_m * np.array([np.cos(yaw), np.sin(yaw), 0.0])
    turn = yaw + np.radians(yaw_deg)
    tilt = np.radians(tilt_deg)
    about_z = np.array([np.cos(turn / 2), 0.0, 0.0, np.sin(turn / 2)])
    about_x = np.array([np.cos(tilt / 2), np.sin(tilt / 2), 0.0, 0.0])
    quat = np.empty(4)
    mujoco.mju_mulQuat(quat, about_z, about_x)
    half = world.block_edge("cube_h0") / 2.0
    pos[2] = TABLE_Z + half * (np.cos(tilt) + np.sin(tilt)) + 1e-4
    world.set_block_pose("cube_h0", pos, quat)
    seen = perceive(world, _threshold_frame())
    reading = seen.readings["cube_h0"]
    assert seen.readings.keys() == {"cube_h0"}
    return seen.cells.get("cube_h0"), seen.faults.get("cube_h0"), reading


@pytest.mark.parametrize(("offset_mm", "fault"), [(9.0, None), (-9.0, None), (11.0, "off-lattice"),
                                                  (-11.0, "off-lattice")])  # fmt: skip
def test_position_threshold_is_0_2_edge(world: World, offset_mm: float, fault: str | None) -> None:
    assert BLOCK_EDGE * 0.2 == pytest.approx(0.010)
    cell, seen_fault, reading = _read_one(world, offset_mm / 1000.0, 0.0, 0.0)
    assert reading.offset_m == pytest.approx(abs(offset_mm) / 1000.0, abs=2e-4)
    assert seen_fault == fault
    assert cell == ((1, 0, 0) if fault is None else None)


@pytest.mark.parametrize(
    ("yaw_deg", "fault"),
    [(9.0, None), (-9.0, None), (81.0, None), (99.0, None), (11.0, "off-lattice"),
     (-11.0, "off-lattice"), (79.0, "off-lattice"), (101.0, "off-lattice")],
)  # fmt: skip
def test_yaw_threshold_is_10_degrees_mod_90(
    world: World, yaw_deg: float, fault: str | None
) -> None:
    cell, seen_fault, reading = _read_one(world, 0.0, yaw_deg, 0.0)
    folded = (yaw_deg + 45.0) % 90.0 - 45.0
    assert reading.yaw_offset_deg == pytest.approx(folded, abs=1e-6)
    assert seen_fault == fault
    assert cell == ((1, 0, 0) if fault is None else None)


@pytest.mark.parametrize(("tilt_deg", "fault"), [(9.0, None), (11.0, "toppled")])
def test_tilt_threshold_is_10_degrees(world: World, tilt_deg: float, fault: str | None) -> None:
    cell, seen_fault, reading = _read_one(world, 0.0, 0.0, tilt_deg)
    assert reading.tilt_deg == pytest.approx(tilt_deg, abs=1e-6)
    assert seen_fault == fault
    assert cell == ((1, 0, 0) if fault is None else None)
