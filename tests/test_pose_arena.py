"""The shared pose buffers: slots that do not overlap, their hand-over, and a writer that
reads them."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
import pytest

from scenarios import pose_arena, recording, recording_writer
from scenarios.pose_arena import Arena, read_slot, release_slot
from tests.recorded_poses import body_column, pose_chunks, rows_per_body

needs_memfd = pytest.mark.skipif(not hasattr(os, "memfd_create"), reason="Linux memfds")


@needs_memfd
def test_slots_do_not_overlap_and_come_back() -> None:
    arena = Arena.create(size=64 * 1024)
    assert arena is not None
    first = arena.take(16, 5)
    second = arena.take(16, 5)
    assert first is not None and second is not None
    need = pose_arena.slot_bytes(16, 5)
    offsets = sorted(s.offset for s in (*first, *second))
    assert offsets == [0, need, 2 * need, 3 * need]
    assert arena.take(1000, 5) is None  # no room: the recorder sends through the pipe
    arena.give(first)
    arena.give(second)
    assert arena._free == [(0, 64 * 1024)]  # merged back into one


@needs_memfd
def test_a_slot_is_the_writers_until_it_is_read() -> None:
    arena = Arena.create(size=64 * 1024)
    assert arena is not None
    slots = arena.take(8, 3)
    assert slots is not None
    slot = slots[0]
    slot.rows[:2] = np.arange(6, dtype=np.float64).reshape(2, 3)
    slot.times[:2] = [0.0, 0.5]
    ref = slot.send(2)
    assert slot.busy and not slots[1].busy
    rows, times = read_slot(arena.buffer, ref)
    np.testing.assert_array_equal(rows, [[0, 1, 2], [3, 4, 5]])
    np.testing.assert_array_equal(times, [0.0, 0.5])
    release_slot(arena.buffer, ref)
    assert not slot.busy


@needs_memfd
def test_reused_memory_starts_free() -> None:
    """A slot over memory another recorder's samples filled is free, whatever lies there
    (a stale busy word once hung the next recorder)."""
    arena = Arena.create(size=64 * 1024)
    assert arena is not None
    big = arena.take(32, 9)
    assert big is not None
    for slot in big:
        slot.rows[:] = 7.0
        slot.times[:] = 7.0
    arena.give(big)
    small = arena.take(8, 2)
    assert small is not None
    assert not any(slot.busy for slot in small)


TINY = """
<mujoco><worldbody><body name="box" pos="0 0 0.5"><freejoint/>
<geom type="box" size="0.05 0.05 0.05"/></body></worldbody></mujoco>
"""


@needs_memfd
def test_a_recorder_samples_into_the_writers_memory(tmp_path: Path) -> None:
    """Through the writer process, the samples travel in the arena and their poses read
    back as sampled (the box's height at each sample's time: its qpos; `xpos` after a step
    is still the pose before it); the recorder's slots go back when it closes."""
    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    writer = recording_writer.writer()
    assert isinstance(writer, recording_writer.ProcessWriter) and writer._arena is not None
    free = sum(length for _, length in writer._arena._free)
    rec = recording.Recorder(tmp_path / "a.rrd", model, flush_every=8)
    assert rec._slots is not None
    heights = []
    for _ in range(30):
        for _ in range(5):
            mujoco.mj_step(model, data)
        rec.record_pose(data)
        heights.append(float(data.qpos[2]))
    taken = free - sum(length for _, length in writer._arena._free)
    assert taken == 2 * pose_arena.slot_bytes(8, model.nq + 7 * model.nmocap)
    rec.close()
    assert sum(length for _, length in writer._arena._free) == free
    _, positions = body_column(pose_chunks(tmp_path / "a.rrd"), "box", "Transform3D:translation")
    written = [row[0][2] for row in positions]
    assert len(written) == 30  # falling: every sample moved
    np.testing.assert_allclose(written, heights, rtol=1e-6)


@needs_memfd
def test_a_recorder_never_waits_for_a_busy_slot(tmp_path: Path) -> None:
    """While the writer still holds both slots (it may still be starting), batches go down
    the pipe from the recorder's own buffers, and the file has every sample."""
    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    rec = recording.Recorder(tmp_path / "b.rrd", model, flush_every=4)
    assert rec._slots is not None
    sent = []
    original = rec._send
    rec._send = lambda message: (sent.append(message), original(message))[1]  # type: ignore[method-assign]
    for slot in rec._slots:  # as if the writer had not read them yet
        slot._busy[0] = 1
    for _ in range(12):
        mujoco.mj_step(model, data)
        rec.record_pose(data)
    for slot in rec._slots:
        slot._busy[0] = 0
    for _ in range(12):
        mujoco.mj_step(model, data)
        rec.record_pose(data)
    rec.close()
    kinds = [type(m[2]).__name__ for m in sent if m[0] == "poses"]
    # the first batch was in a slot already; then our own buffers, until a slot is free
    assert kinds[:3] == ["SlotRef", "ndarray", "ndarray"] and "SlotRef" in kinds[3:]
    assert rows_per_body(pose_chunks(tmp_path / "b.rrd"))["box"] == 24
