"""The vacuum cup: the robot alone builds every 4-block structure (and a few 5-block ones)
from a random anchor, corner cells included, checked through perception; blocks already
built stay put; a cup that cannot hold its cube raises SuctionLost."""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import mujoco
import numpy as np
import pytest

from planner.errors import GraspLost, SuctionLost
from planner.pick_place import PickPlace, PlaceSettings
from planner.reach import placeable
from ppbr.blocks import canonical, enumerate_structures
from scenarios.commands.place import build_order
from sim.angles import yaw_quat
from sim.layout import WORKSPACE
from sim.perception import LatticeFrame, perceive
from sim.targets import robot_target
from sim.world import World

pytestmark = pytest.mark.slow

STILL = 1e-3  # built blocks move less than this while a later block is placed (m)
POSITION_TOL = 2e-3
YAW_TOL = math.radians(1.0)
@cache
def _four():  # built by a test, not at import
    return enumerate_structures(4)


FIVE_SAMPLE = 3  # 5-block structures drawn (seeded) from the 5-block enumeration


@pytest.fixture(scope="module")
def world() -> World:
    return World.load(gripper="suction")


@pytest.fixture(scope="module")
def planner() -> PickPlace:
    # The robot builds alone: no parking at the ready pose between its own placements
    # (about a second of simulated time each), to keep the suite short.
    return PickPlace(PlaceSettings(park=False), gripper="suction")


def _five() -> list[tuple[tuple[int, int, int], ...]]:
    structures = enumerate_structures(5)
    rng = np.random.default_rng(5)
    return [structures[i] for i in rng.choice(len(structures), FIVE_SAMPLE, replace=False)]


def test_there_are_fifteen_four_block_structures() -> None:
    assert len(_four()) == 15


def _build(world: World, planner: PickPlace, shape: tuple[tuple[int, int, int], ...],
           seed: int) -> None:
    rng = np.random.default_rng(seed)
    frame = LatticeFrame.on_table(rng.uniform(*WORKSPACE.x), rng.uniform(*WORKSPACE.y),
                                  rng.uniform(-math.pi, math.pi))
    world.reset(seed)
    built: dict[str, tuple[int, int, int]] = {}
    for cell in build_order(shape, rng):
        assert placeable("suction", set(built.values()), cell) is None
        block = world.next_block("robot")
        before = {b: world.block_pose(b)[0] for b in built}
        # As the episode loop does: the cell in the perceived frame, corrected by where its
        # touching neighbours are (a corner cell at its bare lattice point, between two
        # blocks each 0.3 mm into it, shoved one by 2.2 mm).
        if built:
            seen = perceive(world, near=np.asarray(frame.origin))
            assert seen.frame is not None
            local = seen.frame.world_to_cell(frame.cell_to_world(cell)[0])[0]
            target = robot_target(seen, local)
            pos, yaw = target.pos, target.yaw
        else:
            pos, yaw = frame.cell_to_world(cell)
        result = planner.place_block(world, block, pos, yaw)
        built[block] = cell
        for other, old in before.items():
            moved = float(np.linalg.norm(world.block_pose(other)[0] - old))
            assert moved < STILL, f"{other} moved {moved * 1e3:.2f} mm while placing {cell}"
        lattice, _ = frame.cell_to_world(cell)
        off = float(np.linalg.norm(world.block_pose(block)[0] - lattice))
        assert off < POSITION_TOL, (shape, cell, result, off)
        assert result.yaw_error < YAW_TOL, (shape, cell, result)
        seen = perceive(world, near=np.asarray(frame.origin))
        assert seen.faults == {}, (shape, cell, seen.faults)
        assert seen.state == canonical(built.values())
    assert seen.state == canonical(shape)
    assert all(w.number == 0 for w in world.data.warning)


@pytest.mark.parametrize("index", range(len(_four())))
def test_robot_builds_every_four_block_structure(
    world: World, planner: PickPlace, index: int
) -> None:
    _build(world, planner, _four()[index], seed=100 + index)


@pytest.mark.parametrize("shape", _five(), ids=lambda s: "-".join("".join(map(str, c)) for c in s))
def test_robot_builds_sampled_five_block_structures(
    world: World, planner: PickPlace, shape: tuple[tuple[int, int, int], ...]
) -> None:
    _build(world, planner, shape, seed=200 + sum(sum(c) for c in shape))


def test_corner_cell_between_two_neighbours(world: World, planner: PickPlace) -> None:
    # The jaws cannot place here (UnreachableTarget: neighbours across both axes).
    world.reset(3)
    centre = np.array([0.5, 0.0, 0.025])
    world.set_block_pose("cube_h0", centre + [0.05, 0, 0])
    world.set_block_pose("cube_h1", centre + [0, 0.05, 0])
    world.settle(1.0)
    result = planner.place_block(world, "cube_r0", centre, 0.0)
    assert result.position_error < POSITION_TOL and result.others_moved < STILL, result


def test_a_cube_too_heavy_for_the_cup_is_suction_lost(world: World) -> None:
    # 4 kg weighs 39 N, twice the cup's 20 N: the cup lifts off without it, twice.
    planner = PickPlace(gripper="suction")
    world.reset(5)
    body = world.body_id("cube_r1")
    mass, inertia = world.model.body_mass[body], world.model.body_inertia[body].copy()
    world.model.body_mass[body] = 4.0
    world.model.body_inertia[body] = inertia * 4.0 / mass
    mujoco.mj_setConst(world.model, world.data)
    attempts = []
    original = planner._attempt

    def counting(*args: Any) -> None:
        attempts.append(1)
        original(*args)

    planner._attempt = counting  # type: ignore[method-assign]
    try:
        with pytest.raises(SuctionLost):
            planner.place_block(world, "cube_r1", np.array([0.5, 0.0, 0.025]), 0.0)
    finally:
        world.model.body_mass[body], world.model.body_inertia[body] = mass, inertia
        mujoco.mj_setConst(world.model, world.data)
    assert len(attempts) == 2
    assert issubclass(SuctionLost, GraspLost)


def test_planner_and_world_grippers_must_match(world: World) -> None:
    with pytest.raises(ValueError):
        PickPlace(gripper="jaws").place_block(world, "cube_r0", np.array([0.5, 0, 0.025]), 0.0)


def _intruding_corner(world: World) -> tuple[LatticeFrame, np.ndarray]:
    """Human blocks at (1, 0, 0) and (0, 1, 0) of a lattice, each 3 mm into the corner cell
    (1, 1, 0), as a noisy human leaves them; returns the perceived frame's corner target."""
    world.reset(21)
    frame = LatticeFrame.on_table(0.5, 0.0, math.radians(20.0))
    c, s = math.cos(frame.yaw), math.sin(frame.yaw)
    x_axis, y_axis = np.array([c, s, 0.0]), np.array([-s, c, 0.0])
    for block, cell, push in (("cube_h0", (0, 0, 0), np.zeros(3)),
                              ("cube_h1", (1, 0, 0), 0.003 * y_axis),
                              ("cube_h2", (0, 1, 0), 0.003 * x_axis)):
        pos, yaw = frame.cell_to_world(cell)
        world.set_block_pose(block, pos + push, yaw_quat(yaw))
    world.settle(1.0)
    return frame, frame.cell_to_world((1, 1, 0))[0]


def test_robot_target_keeps_clear_of_intruding_human_blocks(
    world: World, planner: PickPlace
) -> None:
    frame, _ = _intruding_corner(world)
    seen = perceive(world, near=np.asarray(frame.origin))
    assert seen.faults == {} and seen.frame is not None
    cell = seen.frame.world_to_cell(frame.cell_to_world((1, 1, 0))[0])[0]
    target = robot_target(seen, cell)
    assert np.linalg.norm(target.shift) > 3e-3 and not target.clamped
    result = planner.place_block(world, world.next_block("robot"), target.pos, target.yaw)
    assert result.others_moved < 1e-4, result
    assert perceive(world, near=np.asarray(frame.origin)).faults == {}


def test_the_bare_lattice_point_shoves_them(world: World, planner: PickPlace) -> None:
    # The same corner at its lattice point: the cube comes down 3 mm into both neighbours.
    _, lattice = _intruding_corner(world)
    try:
        result = planner.place_block(world, world.next_block("robot"), lattice, math.radians(20.0))
        moved = result.others_moved
    except GraspLost:
        moved = math.inf  # knocked off the cup by a neighbour on the way down
    assert moved > 1e-3
