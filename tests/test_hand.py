"""sim.hand: the human's hand sets cubes down on lattice cells within 1 mm and 0.1 degree."""

from __future__ import annotations

import numpy as np
import pytest

from sim.errors import HandError, PlacementFailed, SupplyEmpty
from sim.hand import Hand
from sim.layout import TABLE_Z, WORKSPACE
from sim.perception import LatticeFrame
from sim.world import World

# What the hand achieves, measured (issue 14, 2 ms step): at most 0.61 mm over 300 placements,
# 0.37 mm and a yaw error below 1e-4 degrees over the 150 of CELLS at seeds 0-24, neighbours
# moved at most 0.025 mm; at the 3 ms step the 150 give 0.37 mm and 0.026 mm.
# The bounds leave room for physics noise, not for a hand that misses.
POSITION_TOL = 1e-3
YAW_TOL_DEG = 0.1
NEIGHBOUR_TOL = 2e-4

# A structure that uses every kind of placement: on the table, beside a block on all four
# faces of the anchor, on top of a block, and on top of a column.
CELLS = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0)]


@pytest.fixture(scope="module")
def world() -> World:
    return World.load()


def _random_frame(seed: int) -> LatticeFrame:
    rng = np.random.default_rng(seed)
    x = rng.uniform(*WORKSPACE.x)
    y = rng.uniform(*WORKSPACE.y)
    return LatticeFrame.on_table(x, y, rng.uniform(-np.pi, np.pi))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_places_cells_within_tolerance(world: World, seed: int) -> None:
    world.reset(seed, jitter_m=0.004, jitter_yaw_deg=5.0)
    hand = Hand(world)
    frame = _random_frame(seed)
    placed: list[str] = []
    for cell in CELLS:
        before = {b: world.block_pose(b)[0] for b in placed}
        placement = hand.place_cell(frame, cell)
        target, _ = frame.cell_to_world(cell)
        pos, _ = world.block_pose(placement.block_id)
        assert placement.settled
        assert np.linalg.norm(pos - target) == pytest.approx(placement.position_error)
        assert placement.position_error <= POSITION_TOL, (cell, placement)
        assert placement.yaw_error_deg <= YAW_TOL_DEG, (cell, placement)
        for block, old in before.items():
            moved = np.linalg.norm(world.block_pose(block)[0] - old)
            assert moved < NEIGHBOUR_TOL, f"placing {cell} moved {block} by {moved * 1e3:.2f} mm"
        assert hand.held() is None
        placed.append(placement.block_id)


def test_places_on_top_of_a_column(world: World) -> None:
    world.reset(3)
    hand = Hand(world)
    frame = LatticeFrame.on_table(0.45, -0.05, 0.25)
    for cell in [(0, 0, 0), (0, 0, 1), (0, 0, 2)]:
        placement = hand.place_cell(frame, cell)
        assert placement.position_error <= POSITION_TOL
        assert placement.yaw_error_deg <= YAW_TOL_DEG


def test_only_the_humans_cubes(world: World) -> None:
    world.reset(0)
    hand = Hand(world)
    with pytest.raises(HandError, match="cube_r0"):
        hand.place("cube_r0", np.array([0.5, 0.0, 0.025]), 0.0)


def test_a_cube_let_go_in_mid_air_falls_and_is_reported(world: World) -> None:
    world.reset(0)
    hand = Hand(world)
    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    with pytest.raises(PlacementFailed, match="cube_h0"):
        hand.place_cell(frame, (0, 0, 2))
    pos, _ = world.block_pose("cube_h0")
    assert pos[2] < TABLE_Z + 0.05


def test_carry_holds_a_cube_in_the_air_until_released(world: World) -> None:
    world.reset(0)
    hand = Hand(world)
    hover = np.array([0.5, 0.0, 0.2])
    hand.carry("cube_h2", hover, 0.3)
    assert hand.held() == "cube_h2"
    world.step(250)
    pos, _ = world.block_pose("cube_h2")
    assert np.linalg.norm(pos - hover) < 1e-3
    with pytest.raises(HandError, match="holds cube_h2"):
        hand.carry("cube_h3", hover, 0.0)
    assert hand.release().settled
    assert hand.held() is None
    assert world.block_pose("cube_h2")[0][2] < 0.03


def test_supply_runs_out(world: World) -> None:
    world.reset(0)
    hand = Hand(world)
    for i in range(6):
        world.set_block_pose(f"cube_h{i}", np.array([0.3 + 0.08 * i, 0.0, 0.025]))
    with pytest.raises(SupplyEmpty, match="empty"):
        hand.next_block()


def test_refuses_targets_off_the_table(world: World) -> None:
    world.reset(0)
    hand = Hand(world)
    with pytest.raises(HandError, match="not above the table"):
        hand.place("cube_h0", np.array([1.5, 0.0, 0.025]), 0.0)
    with pytest.raises(HandError, match="not above the table"):
        hand.place("cube_h0", np.array([0.5, 0.0, -0.1]), 0.0)
    assert hand.held() is None


@pytest.mark.parametrize("intrusion", [4e-4, 8e-4])
def test_makes_room_for_a_neighbour_slightly_into_the_cell(world: World, intrusion: float) -> None:
    """A neighbour placed a little off (as the robot's are) is not pushed by the new cube."""
    world.reset(0)
    hand = Hand(world)
    frame = LatticeFrame.on_table(0.5, 0.0, 0.5)
    hand.place_cell(frame, (0, 0, 0))
    pos, yaw = frame.cell_to_world((1, 0, 0))
    towards = frame.cell_to_world((2, 0, 0))[0] - pos
    neighbour = pos + intrusion * towards / np.linalg.norm(towards)
    half = yaw / 2.0
    world.set_block_pose("cube_r0", neighbour, np.array([np.cos(half), 0.0, 0.0, np.sin(half)]))
    world.settle(1.0)
    before = {b: world.block_pose(b)[0] for b in ("cube_h0", "cube_r0")}
    placement = hand.place_cell(frame, (2, 0, 0))
    for block, old in before.items():
        moved = np.linalg.norm(world.block_pose(block)[0] - old)
        assert moved < 1e-4, f"{block} moved {moved * 1e3:.3f} mm"
    assert placement.position_error <= POSITION_TOL
