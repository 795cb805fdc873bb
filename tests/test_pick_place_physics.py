"""The robot builds the paper's structures by friction grasps, checked through perception."""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
import pytest

from planner.errors import BlockFell, GraspLost, PlacementMissed, UnreachableTarget
from planner.pick_place import PickPlace
from ppbr.blocks import canonical
from scenarios.commands import place
from sim.angles import yaw_quat
from sim.layout import WORKSPACE
from sim.perception import LatticeFrame, perceive
from sim.world import World

pytestmark = pytest.mark.slow

# The paper's states and goals (SPEC §2), each in a gravity-buildable order.
STRUCTURES: dict[str, list[tuple[int, int, int]]] = {
    "PartialUp": [(0, 0, 0), (0, 0, 1)],
    "PartialSide": [(0, 0, 0), (1, 0, 0)],
    "T": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)],
    "L": [(0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 0)],
}
STILL = 1e-3  # blocks already built move less than this while the next one is placed


@pytest.fixture(scope="module")
def world() -> World:
    return World.load()


@pytest.fixture(scope="module")
def planner() -> PickPlace:
    return PickPlace()


def _random_frame(rng: np.random.Generator) -> LatticeFrame:
    return LatticeFrame.on_table(
        rng.uniform(*WORKSPACE.x), rng.uniform(*WORKSPACE.y), rng.uniform(-math.pi, math.pi)
    )


@pytest.mark.parametrize("name", list(STRUCTURES))
def test_robot_builds_structure_from_random_anchor(
    world: World, planner: PickPlace, name: str
) -> None:
    rng = np.random.default_rng(sum(map(ord, name)))
    frame = _random_frame(rng)
    world.reset(1)
    built: dict[str, tuple[int, int, int]] = {}
    for cell, block in zip(STRUCTURES[name], world.block_ids("robot"), strict=False):
        before = {b: world.block_pose(b)[0] for b in built}
        pos, yaw = frame.cell_to_world(cell)
        result = planner.place_block(world, block, pos, yaw)
        built[block] = cell
        for other, old in before.items():
            moved = np.linalg.norm(world.block_pose(other)[0] - old)
            assert moved < STILL, f"{other} moved {moved * 1e3:.2f} mm while placing {block}"
        assert result.position_error < 0.002, f"{block} at {cell}: {result}"
        assert result.yaw_error < math.radians(1.0)
        seen = perceive(world, near=np.asarray(frame.origin))
        assert seen.faults == {}
        assert seen.state == canonical(built.values())
        assert set(seen.cells) == set(built)
    assert seen.state == canonical(STRUCTURES[name])
    assert all(w.number == 0 for w in world.data.warning)


def test_target_out_of_reach_is_unreachable(world: World, planner: PickPlace) -> None:
    world.reset(2)
    with pytest.raises(UnreachableTarget):
        planner.place_block(world, "cube_r0", np.array([1.05, 0.0, 0.025]), 0.0)
    assert world.on_supply("cube_r0")


def test_cell_between_perpendicular_neighbours_is_unreachable(
    world: World, planner: PickPlace
) -> None:
    # Neighbours along x and along y leave the jaws no axis to close on.
    world.reset(3)
    centre = np.array([0.5, 0.0, 0.025])
    world.set_block_pose("cube_h0", centre + [0.05, 0, 0])
    world.set_block_pose("cube_h1", centre + [0, 0.05, 0])
    with pytest.raises(UnreachableTarget):
        planner.place_block(world, "cube_r0", centre, 0.0)


def test_toppled_block_is_reported(planner: PickPlace) -> None:
    # Held at a 30 deg lean by gravity compensation: tilted from every face-down orientation.
    world = World.load()  # its own: the model is changed
    world.reset(4)
    pos, _ = world.block_pose("cube_r3")
    world.model.body_gravcomp[world.body_id("cube_r3")] = 1.0
    lean = math.radians(30.0)
    world.set_block_pose("cube_r3", pos + [0, 0, 0.02],
                         np.array([math.cos(lean / 2), math.sin(lean / 2), 0.0, 0.0]))
    with pytest.raises(BlockFell, match="not upright"):
        planner.place_block(world, "cube_r3", np.array([0.5, 0.0, 0.025]), 0.0)


def test_cube_on_its_side_is_upright_and_placed(world: World, planner: PickPlace) -> None:
    # SPEC 3: a cube resting on any face is upright, for the planner as for perception.
    world.reset(4)
    pos, _ = world.block_pose("cube_r3")
    on_side = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0])
    world.set_block_pose("cube_r3", pos, on_side)
    world.settle(1.0)
    result = planner.place_block(world, "cube_r3", np.array([0.5, 0.0, 0.025]), 0.0)
    assert result.position_error < 2e-3 and result.yaw_error < math.radians(1.0)


def test_too_heavy_a_block_slips_out_and_is_retried_once(world: World) -> None:
    # 4 kg is beyond what the 5 N pads can hold by friction: the grasp slips on every lift.
    planner = PickPlace()
    world.reset(5)
    body = world.body_id("cube_r1")
    mass, inertia = world.model.body_mass[body], world.model.body_inertia[body].copy()
    world.model.body_mass[body] = 4.0
    world.model.body_inertia[body] = inertia * 4.0 / mass
    mujoco.mj_setConst(world.model, world.data)  # derived masses and constraint scaling
    attempts = []
    original = planner._attempt

    def counting(*args: Any) -> None:
        attempts.append(1)
        original(*args)

    planner._attempt = counting  # type: ignore[method-assign]
    try:
        with pytest.raises(GraspLost):
            planner.place_block(world, "cube_r1", np.array([0.5, 0.0, 0.025]), 0.0)
    finally:
        world.model.body_mass[body], world.model.body_inertia[body] = mass, inertia
        mujoco.mj_setConst(world.model, world.data)
    assert len(attempts) == 2


def test_placement_at_a_yawed_target_takes_the_targets_yaw(
    world: World, planner: PickPlace
) -> None:
    world.reset(6)
    target_yaw = math.radians(37.0)
    result = planner.place_block(world, "cube_r2", np.array([0.55, 0.08, 0.025]), target_yaw)
    _, quat = world.block_pose("cube_r2")
    assert result.yaw_error < math.radians(1.0)
    assert result.position_error < 0.002
    # Cross-check the reported error against the pose itself (mod 90 deg).
    expected = yaw_quat(target_yaw)
    dot = abs(float(np.dot(quat, expected)))
    quarter_turns = [abs(float(np.dot(quat, yaw_quat(target_yaw + k * math.pi / 2))))
                     for k in range(4)]
    assert max(quarter_turns + [dot]) > math.cos(math.radians(1.0) / 2)


class _MissFirst(PickPlace):
    """Delivers the first `misses` attempts 2 cm beside the target (a stand-in for a bad
    placement), so that verification and the retry are exercised by real physics."""

    def __init__(self, misses: int) -> None:
        super().__init__()
        self.misses = misses

    def _deliver(self, *args: Any) -> None:
        if self.misses > 0:
            self.misses -= 1
            args = (*args[:5], args[5] + np.array([0.02, 0.0, 0.0]), *args[6:])  # target_pos
        super()._deliver(*args)


def test_missed_placement_is_detected_and_retried_from_a_fresh_grasp(world: World) -> None:
    world.reset(7)
    target = np.array([0.5, -0.05, 0.025])
    result = _MissFirst(misses=1).place_block(world, "cube_r4", target, 0.2)
    assert result.attempts == 2
    assert result.position_error < 0.002


def test_placement_missed_twice_raises(world: World) -> None:
    world.reset(8)
    target = np.array([0.45, 0.05, 0.025])
    with pytest.raises(PlacementMissed):
        _MissFirst(misses=2).place_block(world, "cube_r5", target, -0.4)
    pos, _ = world.block_pose("cube_r5")
    assert np.linalg.norm(pos - target) > 0.015  # it really lies beside the target


def test_side_placement_beside_the_base_lands_on_its_cell(world: World, planner: PickPlace) -> None:
    # `ppbr-sim place` trial 49, seed 7: an anchor with a cube on top and a neighbour towards
    # the base, then a robot side placement two cells from the anchor, tool near x = 0.25 m.
    # Before the fix the IK jumped round the arm's null space on the lift after the release,
    # and the open jaws swung back onto the cube: 4.4 mm / 4.8 deg from its target.
    world.reset(1)
    frame = LatticeFrame.on_table(0.3538, -0.0767, math.radians(-172.3))
    for block, cell in (("cube_h0", (0, 0, 0)), ("cube_h1", (1, 0, 0)), ("cube_h2", (0, 0, 1))):
        pos, yaw = frame.cell_to_world(cell)
        world.set_block_pose(block, pos, yaw_quat(yaw))
    world.settle(1.0)
    pos, yaw = frame.cell_to_world((2, 0, 0))
    assert pos[0] < 0.26
    result = planner.place_block(world, "cube_r1", pos, yaw)
    assert result.position_error < 0.002, result
    assert result.yaw_error < math.radians(1.0), result
    assert result.others_moved < STILL
    seen = perceive(world, near=np.asarray(frame.origin))
    assert seen.faults == {}
    assert seen.state == canonical([(0, 0, 0), (1, 0, 0), (0, 0, 1), (2, 0, 0)])


@pytest.mark.parametrize("yaw_deg", [-175.0, 165.0])
def test_side_placement_at_the_base_leaves_its_neighbours_in_place(
    world: World, planner: PickPlace, yaw_deg: float
) -> None:
    # The geometry of the failure measured in `ppbr-sim place --trials 200 --seed 7` (shared
    # generator, trial 145): a robot side placement at cell (2, 0, 0), x = 0.26, y = 0.12,
    # beside the base. Before the fix the IK's null-space jumps swept the held cube or the
    # open jaws through the structure: the neighbours moved 15 mm and 18 mm (off-lattice).
    world.reset(1)
    yaw = math.radians(yaw_deg)
    beside = np.array([0.26, 0.12])
    origin = beside - 2 * 0.05 * np.array([math.cos(yaw), math.sin(yaw)])
    frame = LatticeFrame.on_table(origin[0], origin[1], yaw)
    for block, cell in (("cube_r0", (0, 0, 0)), ("cube_h1", (1, 0, 0))):
        pos, cell_yaw = frame.cell_to_world(cell)
        world.set_block_pose(block, pos, yaw_quat(cell_yaw))
    world.settle(1.0)
    pos, cell_yaw = frame.cell_to_world((2, 0, 0))
    result = planner.place_block(world, "cube_r1", pos, cell_yaw)
    assert result.others_moved < STILL, result
    assert result.position_error < 0.002, result
    assert result.yaw_error < math.radians(2.0), result
    seen = perceive(world, near=np.asarray(frame.origin))
    assert seen.faults == {}
    assert seen.state == canonical([(0, 0, 0), (1, 0, 0), (2, 0, 0)])


def test_held_cube_is_corrected_clear_of_its_support(world: World) -> None:
    # Corrected while pressed onto its support, a cube sticks there, the pads take up the
    # tool's moves and the cube springs off when the jaws open (4.0 mm error on an up
    # placement, place trial 102, seed 7). Every correction must find it touching only the
    # pads.
    planner = PickPlace()
    fingers = {world.model.body(name).id for name in ("finger_left", "finger_right")}
    touching: list[set[str]] = []
    original = planner._correct

    def checked(w: World, mover: Any, tool: Any, block_id: str, *rest: Any) -> Any:
        result = original(w, mover, tool, block_id, *rest)
        body = w.body_id(block_id)
        others = set()
        for contact in w.data.contact[: w.data.ncon]:
            geom_body = w.model.geom_bodyid
            pair = {int(geom_body[contact.geom1]), int(geom_body[contact.geom2])}
            if body in pair and not (pair - {body}) <= fingers:
                others.add(str(sorted(pair - {body})))
        touching.append(others)
        return result

    planner._correct = checked  # type: ignore[method-assign]
    world.reset(9)
    base = np.array([0.45, 0.0, 0.025])
    world.set_block_pose("cube_h0", base, yaw_quat(0.3))
    world.settle(1.0)
    result = planner.place_block(world, "cube_r2", base + [0, 0, 0.05], 0.3)
    assert result.position_error < 0.002
    assert len(touching) >= 2
    assert all(not t for t in touching), touching


def test_place_trials_draw_from_their_own_generators(monkeypatch: pytest.MonkeyPatch) -> None:
    # Which trials fail depends on (seed, trial) alone: a stand-in trial fails on its first draw.
    def fake_trial(world: Any, planner: Any, hand: Any, rng: np.random.Generator,
                   tally: place.Tally) -> str | None:
        return "unlucky" if rng.random() < 0.3 else None

    monkeypatch.setattr(place, "run_trial", fake_trial)
    expected = [k for k in range(3, 13) if place.trial_rng(5, k).random() < 0.3]
    outcome = place.run_trials(10, 5, start=3)
    assert list(outcome.failed_trials) == expected
    assert outcome.successes == 10 - len(expected)
    assert [f.split(":")[0] for f in outcome.failures] == [f"trial {k}" for k in expected]
    report = outcome.to_json()
    assert report["failed_trials"] == expected
    assert set(report) >= {"trials", "success_rate", "position_error_mm", "yaw_error_deg",
                           "real_time_factor", "ik_solve_ms", "failed_trials", "outliers"}
    alone = place.run_trials(1, 5, start=expected[-1])
    assert list(alone.failed_trials) == [expected[-1]]


def test_a_place_trial_replays_alone() -> None:
    # Trial 1 of seed 3 run after trial 0 and run on its own: the same physics, bit for bit.
    both = place.run_trials(2, 3)
    alone = place.run_trials(1, 3, start=1)
    assert alone.successes == 1 and both.successes == 2
    count = len(alone.position_errors_mm)
    assert both.position_errors_mm[-count:] == alone.position_errors_mm
    assert both.yaw_errors_deg[-count:] == alone.yaw_errors_deg


def test_outlying_placements_are_listed_with_their_trials() -> None:
    outcome = place.Outcome(
        trials=3, successes=3,
        position_errors_mm=(0.3, 2.5, 0.4, 0.2), yaw_errors_deg=(0.1, 0.2, 1.3, 0.1),
        physics_rtf=20.0, end_to_end_rtf=10.0, ik_solve_ms=(0.2,), failures=(),
        placement_trials=(4, 4, 7, 9),
    )
    assert outcome.outliers == [
        {"trial": 4, "position_error_mm": 2.5, "yaw_error_deg": 0.2},
        {"trial": 7, "position_error_mm": 0.4, "yaw_error_deg": 1.3},
    ]
    assert outcome.to_json()["outliers"] == outcome.outliers
