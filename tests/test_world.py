"""sim.world: block index, home poses, seeded reset, settling and speed."""

from __future__ import annotations

import time

import numpy as np
import pytest

from sim.angles import cube_yaw
from sim.errors import NotSettled, SceneError, UnknownBlock
from sim.hand import Hand
from sim.layout import BLOCK_EDGE, TABLE_Z, WORKSPACE
from sim.perception import LatticeFrame
from sim.world import World


@pytest.fixture(scope="module")
def world() -> World:
    return World.load()


def test_blocks_and_owners(world: World) -> None:
    ids = world.block_ids()
    assert ids == tuple(f"cube_h{i}" for i in range(6)) + tuple(f"cube_r{i}" for i in range(6))
    assert world.block_ids("human") == ids[:6]
    assert world.block_ids("robot") == ids[6:]
    assert all(world.owner(b) == "robot" for b in world.block_ids("robot"))
    assert all(world.owner(b) == "human" for b in world.block_ids("human"))
    assert world.block_edge("cube_h0") == pytest.approx(BLOCK_EDGE, abs=5e-4)
    with pytest.raises(UnknownBlock, match="cube_x9"):
        world.owner("cube_x9")


def test_home_poses_are_the_supply_rows(world: World) -> None:
    world.reset(0)
    for owner, y in (("human", 0.35), ("robot", -0.35)):
        assert len(world.block_ids(owner)) == 6, owner
        for i, block in enumerate(world.block_ids(owner)):
            pos, quat = world.block_pose(block)
            assert pos[:2] == pytest.approx([0.30 + 0.08 * i, y], abs=1e-9)
            assert pos[2] == pytest.approx(TABLE_Z + BLOCK_EDGE / 2.0, abs=1e-3)
            assert quat == pytest.approx([1.0, 0.0, 0.0, 0.0])
            assert world.on_supply(block)


def test_reset_is_seeded_and_jitter_is_bounded(world: World) -> None:
    def poses(seed: int) -> np.ndarray:
        world.reset(seed, jitter_m=0.004, jitter_yaw_deg=5.0)
        return np.array([np.concatenate(world.block_pose(b)) for b in world.block_ids()])

    a, b, c = poses(7), poses(7), poses(8)
    assert a.shape == (12, 7)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    for block, row in zip(world.block_ids(), a, strict=True):
        home, _ = world.home_pose(block)
        assert np.all(np.abs(row[:2] - home[:2]) <= 0.004)
        assert abs(np.degrees(cube_yaw(row[3:]))) <= 5.0
    world.reset(0)


def test_reset_restores_a_disturbed_world(world: World) -> None:
    world.reset(0)
    reference = world.block_pose("cube_r2")[0]
    world.set_block_pose("cube_r2", np.array([0.5, 0.0, 0.3]))
    world.step(50)
    assert world.time > 0.0
    world.reset(0)
    assert world.time == 0.0
    assert world.block_pose("cube_r2")[0] == pytest.approx(reference)


def test_settle_waits_for_a_dropped_block(world: World) -> None:
    world.reset(0)
    drop = np.array([0.5, 0.0, TABLE_Z + 0.1])
    world.set_block_pose("cube_h0", drop)
    with pytest.raises(NotSettled):
        world.settle(0.05, raise_on_timeout=True)
    result = world.settle(3.0)
    assert result.settled
    assert 0.05 < result.time < 3.0
    pos, _ = world.block_pose("cube_h0")
    assert pos[2] == pytest.approx(TABLE_Z + world.block_edge("cube_h0") / 2.0, abs=5e-4)
    assert world.block_speed("cube_h0") <= 2e-3
    world.reset(0)


def test_load_rejects_a_bad_path(tmp_path) -> None:
    with pytest.raises(SceneError):
        World.load(tmp_path / "missing.xml")


def test_workspace_lies_on_the_table() -> None:
    assert WORKSPACE.contains(np.array([0.5, 0.0]))
    assert not WORKSPACE.contains(np.array([0.5, 0.35]))


@pytest.mark.slow
def test_real_time_factor_at_least_10(world: World) -> None:
    """The whole scene, with the hand building a structure, runs 10x faster than real time.

    CPU time of this process is used, not wall time, so that other jobs on a shared
    machine do not count against the physics.
    """
    world.reset(0)
    hand = Hand(world)
    frame = LatticeFrame.on_table(0.5, 0.0, 0.4)
    start_sim, start_cpu = world.time, time.process_time()
    for cell in [(0, 0, 0), (1, 0, 0), (1, 0, 1), (-1, 0, 0)]:
        hand.place_cell(frame, cell)
    world.settle(1.0)
    factor = (world.time - start_sim) / (time.process_time() - start_cpu)
    print(f"real-time factor {factor:.1f}")
    assert factor >= 10.0
    world.reset(0)


def test_loaded_worlds_have_their_own_models() -> None:
    """World.load reuses the compiled scene, but each world changes only its own copy."""
    first, second = World.load(), World.load()
    assert first.model is not second.model
    first.model.opt.timestep = 0.004
    first.hold_by_friction(True)
    assert second.timestep == 0.003
    assert not second.holding_by_friction
    assert World.load().timestep == 0.003


def test_load_recompiles_a_changed_scene(tmp_path) -> None:
    """The compiled-scene memo is keyed by the files' modification times."""
    import os
    import shutil

    from sim.scene import ASSETS

    for f in ASSETS.glob("*.xml"):
        shutil.copy(f, tmp_path / f.name)
    scene = tmp_path / "scene.xml"
    assert World.load(scene).timestep == 0.003
    scene.write_text(scene.read_text().replace('timestep="0.003"', 'timestep="0.001"'))
    stat = scene.stat()
    os.utime(scene, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000))
    assert World.load(scene).timestep == 0.001


def test_noslip_only_while_holding() -> None:
    """The scene's noslip iterations are for the arm's friction grasp: off until it holds."""
    world = World.load()
    assert world.grasp_noslip_iterations == 3
    assert world.model.opt.noslip_iterations == 0
    world.hold_by_friction(True)
    assert world.model.opt.noslip_iterations == 3
    world.reset(1)
    assert world.model.opt.noslip_iterations == 0


def test_drive_is_a_step_per_row_with_listeners_at_their_steps() -> None:
    """drive(actuators, rows) equals writing each row to the controls and stepping once, and
    calls listeners at the same steps as step() does."""
    from planner.arm import ArmIndex

    a, b = World.load(), World.load()
    actuators = ArmIndex.of(a.model).actuators
    rows = a.data.ctrl[actuators] + np.linspace(0.0, 0.2, 25)[:, None]
    seen_a: list[int] = []
    seen_b: list[int] = []
    a.add_listener(lambda w: seen_a.append(w.steps), every=4)
    b.add_listener(lambda w: seen_b.append(w.steps), every=4)
    a.drive(actuators, rows)
    for row in rows:
        b.data.ctrl[actuators] = row
        b.step()
    assert seen_a == seen_b == [4, 8, 12, 16, 20, 24]
    assert a.steps == b.steps == 25
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)


def test_drive_holds_each_row_for_steps_per_row() -> None:
    """With steps_per_row = 3 each row is held for three steps, as writing it and step(3)."""
    from planner.arm import ArmIndex

    a, b = World.load(), World.load()
    actuators = ArmIndex.of(a.model).actuators
    rows = a.data.ctrl[actuators] + np.linspace(0.0, 0.1, 6)[:, None]
    a.drive(actuators, rows, 3)
    for row in rows:
        b.data.ctrl[actuators] = row
        b.step(3)
    assert a.steps == b.steps == 18
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)


def test_listeners_are_called_at_the_multiples_of_their_intervals() -> None:
    """Each listener runs at the step counts that are multiples of its interval, alone or
    beside another, added mid-interval or left alone when the other is removed."""
    world = World.load()
    seen: dict[str, list[int]] = {"three": [], "five": []}

    def three(w: World) -> None:
        seen["three"].append(w.steps)

    def five(w: World) -> None:
        seen["five"].append(w.steps)

    world.step(7)
    world.add_listener(three, every=3)  # added at step 7: next due at 9
    world.step(8)
    world.add_listener(five, every=5)
    world.step(16)
    world.remove_listener(three)
    world.step(9)
    assert seen["three"] == [9, 12, 15, 18, 21, 24, 27, 30]
    assert seen["five"] == [20, 25, 30, 35, 40]
    assert world.steps == 40


def _weld_and_push(world: World) -> None:
    """Inputs an open-loop run must keep: the hand's weld to a cube on, a force on another."""
    import mujoco

    hand = Hand(world)
    weld = hand._welds["cube_h0"]
    world.data.eq_active[weld] = 1
    cube = world.body_id("cube_r0")
    world.data.xfrc_applied[cube, 2] = 0.5
    mujoco.mj_forward(world.model, world.data)


def test_open_loop_runs_are_the_step_loop_bit_for_bit() -> None:
    """drive, move_mocap and step(n) with a listener that takes samples run inside MuJoCo,
    yet leave every state as the step loop does: controls, mocap poses, an active weld and
    an applied force all stay the inputs of every step."""
    from planner.arm import ArmIndex

    a, b = World.load(), World.load()
    for w in (a, b):
        _weld_and_push(w)
    a.add_listener(lambda w: None, every=4, on_samples=lambda w, s: None)
    actuators = ArmIndex.of(a.model).actuators
    rows = a.data.ctrl[actuators] + np.linspace(0.0, 0.2, 37)[:, None]
    pos0 = a.data.mocap_pos[0].copy()
    positions = pos0 + np.linspace(0.0, 0.05, 29)[:, None] * np.array([1.0, 0.0, -1.0])
    quats = np.tile([1.0, 0.0, 0.0, 0.0], (29, 1))
    a.drive(actuators, rows)
    a.move_mocap(0, positions, quats)
    a.step(23)
    for row in rows:
        b.data.ctrl[actuators] = row
        b.step()
    for pos, quat in zip(positions, quats, strict=True):
        b.data.mocap_pos[0], b.data.mocap_quat[0] = pos, quat
        b.step()
    for _ in range(23):
        b.step()
    assert a.steps == b.steps == 37 + 29 + 23
    for name in ("qpos", "qvel", "ctrl", "mocap_pos", "mocap_quat", "eq_active", "xfrc_applied",
                 "qacc_warmstart"):
        np.testing.assert_array_equal(getattr(a.data, name), getattr(b.data, name), err_msg=name)
    assert a.time == b.time


def test_samples_are_the_states_at_the_listeners_steps() -> None:
    """A listener that takes samples gets, once the world hands them over, the step counts,
    times, joint positions and mocap poses of its own steps in an open-loop run, as the step
    loop has them; a plain listener beside it makes the run go step by step and both are
    called at their steps."""
    from planner.arm import ArmIndex

    world, reference = World.load(), World.load()
    got: list = []
    world.step(2)
    world.add_listener(lambda w: None, every=5, on_samples=lambda w, s: got.append(s))
    actuators = ArmIndex.of(world.model).actuators
    rows = world.data.ctrl[actuators] + np.linspace(0.0, 0.3, 31)[:, None]
    world.drive(actuators, rows)
    assert got == []  # held until handed over
    world.hand_over()
    reference.step(2)
    states = {}
    for row in rows:
        reference.data.ctrl[actuators] = row
        reference.step()
        states[reference.steps] = (reference.time, reference.data.qpos.copy(),
                                   reference.data.mocap_pos.copy())
    assert len(got) == 1
    samples = got[0]
    assert samples.steps.tolist() == [5, 10, 15, 20, 25, 30]
    for i, step in enumerate(samples.steps):
        time_at, qpos, mocap = states[int(step)]
        assert samples.times[i] == time_at
        np.testing.assert_array_equal(samples.qpos[i], qpos)
        np.testing.assert_array_equal(samples.mocap_pos[i], mocap)
    assert samples.mocap_quat.shape == (6, world.model.nmocap, 4)
    # beside a plain listener, the run goes step by step and calls both at their steps
    seen: list[int] = []
    world.add_listener(lambda w: seen.append(w.steps), every=7)
    got.clear()
    world.drive(actuators, rows[:10])
    assert seen == [35, 42] and got == []


def test_a_long_run_s_samples_are_held_and_handed_over_in_batches() -> None:
    """A run longer than OPEN_LOOP_CHUNK records its states chunk by chunk: each listener's
    samples are its own steps, across the chunks' ends, with the step loop's states, handed
    over once its held arrays are full (HELD_SAMPLES, or a chunk's if more) and the rest at
    `hand_over`."""
    from planner.arm import ArmIndex
    from sim.world import HELD_SAMPLES, OPEN_LOOP_CHUNK

    world, reference = World.load(), World.load()
    every: dict[int, list] = {7: [], 1: []}
    for k, got in every.items():
        world.add_listener(lambda w: None, every=k, on_samples=lambda w, s, got=got: got.append(s))
    actuators = ArmIndex.of(world.model).actuators
    count = 2 * OPEN_LOOP_CHUNK + 45
    rows = world.data.ctrl[actuators] + np.linspace(0.0, 0.4, count)[:, None]
    world.drive(actuators, rows)
    full = max(HELD_SAMPLES, OPEN_LOOP_CHUNK)  # an every-step listener holds a chunk's at least
    assert every[7] == [] and [len(s.steps) for s in every[1]] == [full] * 2
    world.hand_over()
    assert [len(s.steps) for s in every[1]] == [full] * 2 + [count - 2 * full]
    qpos = {}
    for row in rows:
        reference.data.ctrl[actuators] = row
        reference.step()
        qpos[reference.steps] = reference.data.qpos.copy()
    for k, got in every.items():
        steps = np.concatenate([s.steps for s in got])
        assert steps.tolist() == list(range(k, count + 1, k))
        for samples in got:
            for step, row in zip(samples.steps, samples.qpos, strict=True):
                np.testing.assert_array_equal(row, qpos[int(step)])
    world.hand_over()  # nothing more is held
    assert len(every[7]) == 1 and len(every[1]) == 3


def test_held_samples_come_before_the_listener_s_next_call_and_the_reset() -> None:
    """A listener sees its steps in order: the samples held from an open-loop run are handed
    over before the world next calls it step by step, and before a reset."""
    world = World.load()
    order: list[int] = []
    world.add_listener(lambda w: order.append(w.steps), every=5,
                       on_samples=lambda w, s: order.extend(s.steps.tolist()))
    world.drive(np.array([0]), np.full((31, 1), float(world.data.ctrl[0])))
    assert order == []
    for _ in range(5):
        world.step()  # one step at a time: a plain call at step 35
    assert order == [5, 10, 15, 20, 25, 30, 35]
    world.drive(np.array([0]), np.full((12, 1), float(world.data.ctrl[0])))
    world.reset()
    assert order[-2:] == [40, 45]


@pytest.mark.parametrize("sampled", [False, True])
def test_a_warning_inside_an_open_loop_run_is_counted_and_the_run_completes(
        sampled: bool) -> None:
    """Rollout stops after a step that raises a MuJoCo warning and clears the counters: the
    world finishes the run step by step and keeps every count, so a bad control in the
    middle of a path leaves the same state, step count, warnings and samples as the step
    loop, and a later clean run does not wipe the count."""
    import mujoco

    def run(open_loop: bool) -> tuple[World, list[int]]:
        world = World.load()
        seen: list[int] = []
        if sampled:
            world.add_listener(lambda w: seen.append(w.steps), every=20,
                               on_samples=(lambda w, s: seen.extend(s.steps.tolist()))
                               if open_loop else None)
        rows = np.full((600, 1), float(world.data.ctrl[0]))
        rows[100] = np.nan
        world.drive(np.array([0]), rows)
        world.drive(np.array([0]), rows[:50].copy() * 0 + world.data.ctrl[0])
        world.hand_over()
        return world, seen

    mujoco.set_mju_user_warning(lambda message: None)  # MuJoCo prints the bad control
    try:
        (a, seen_a), (b, seen_b) = run(True), run(False)
    finally:
        mujoco.set_mju_user_warning(None)
    assert a.steps == b.steps == 650
    assert round(a.time / a.timestep) == 650
    bad = int(mujoco.mjtWarning.mjWARN_BADCTRL)
    assert a.data.warning[bad].number == b.data.warning[bad].number == 1
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    assert seen_a == seen_b == (list(range(20, 651, 20)) if sampled else [])
