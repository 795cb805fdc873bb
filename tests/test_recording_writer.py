"""The writer process: Rerun's calls run outside the episode's process, failures come back to
the recorder, a killed parent's file is still closed, and the thread fallback writes the same
file."""

from __future__ import annotations

import contextlib
import multiprocessing.connection
import os
import subprocess
import sys
import textwrap
import threading
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest
import rerun as rr

from scenarios import recording, recording_writer
from scenarios.recording_scene import SceneModel
from tests.recorded_poses import body_column, pose_chunks, rows_per_body

TINY = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="box" pos="0 0 0.5"><freejoint/><geom name="box" type="box" size="0.05 0.05 0.05"/>
    </body>
  </worldbody>
</mujoco>
"""
ROOT = Path(__file__).resolve().parents[1]


def _record(path: Path, steps: int = 120) -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    with recording.Recorder(path, model, goals=["T"], flush_every=32) as rec:
        for i in range(steps):
            mujoco.mj_step(model, data)
            rec.record_pose(data)
            if i % 40 == 0:
                rec.log_event(f"step {i}")
                rec.log_beliefs({"T": 0.5}, {"T": 0.9})
                rec.checkpoint(wait=i == 0)


def _rows(path: Path) -> Counter[str]:
    """Rows per entity, and each body's pose rows under its name (they share one entity)."""
    rows: Counter[str] = Counter()
    for chunk in rr.chunk.RrdReader(path).stream():
        rows[chunk.entity_path] += chunk.num_rows
    rows.update(rows_per_body(pose_chunks(path)))
    return rows


def test_the_writer_is_a_process_of_its_own(tmp_path: Path) -> None:
    _record(tmp_path / "a.rrd")
    writer = recording_writer.writer()
    assert isinstance(writer, recording_writer.ProcessWriter)
    assert writer._process.pid != os.getpid() and writer.alive
    assert writer.pid == writer._process.pid  # the process the bench reads the CPU time of
    assert _rows(tmp_path / "a.rrd")["box"] > 50  # the falling box


def test_the_thread_writer_writes_the_same_file(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    _record(tmp_path / "process.rrd")
    thread = recording_writer.ThreadWriter()
    monkeypatch.setattr(recording, "writer", lambda: thread)
    _record(tmp_path / "thread.rrd")
    assert thread.pid is None  # no process of its own
    thread.stop()
    assert _rows(tmp_path / "thread.rrd") == _rows(tmp_path / "process.rrd")


def test_a_failure_in_the_writer_reaches_the_recorder(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    rec = recording.Recorder(tmp_path / "bad.rrd", model)
    rec._log("log", "Mesh3D")  # not one the writer builds
    with pytest.raises(RuntimeError, match="cannot log 'Mesh3D'"):
        rec.close()
    _record(tmp_path / "next.rrd")  # the writer goes on with the next recording
    assert _rows(tmp_path / "next.rrd")["box"] > 50


def test_a_dead_writer_is_an_error_and_the_next_recording_starts_another(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    rec = recording.Recorder(tmp_path / "orphan.rrd", model)
    writer = recording_writer.writer()
    assert isinstance(writer, recording_writer.ProcessWriter)
    writer._process.kill()
    writer._process.wait(10)
    with pytest.raises(RuntimeError, match="writer"):
        rec.checkpoint()
        rec.close()
    _record(tmp_path / "after.rrd")
    assert recording_writer.writer() is not writer
    assert _rows(tmp_path / "after.rrd")["box"] > 50


@pytest.mark.slow
def test_a_killed_parent_still_gets_its_file_closed(tmp_path: Path) -> None:
    """The parent dies without closing (SIGKILL-like `os._exit`); the writer reads the end
    of its pipe and closes the file with every pose it was sent. The script has no main
    guard: it runs once (the writer does not re-run it)."""
    path = tmp_path / "killed.rrd"
    script = tmp_path / "script.py"
    script.write_text(textwrap.dedent(f"""
        import os, sys
        import mujoco
        from scenarios import recording
        print("ran", flush=True)
        model = mujoco.MjModel.from_xml_string({TINY!r})
        data = mujoco.MjData(model)
        rec = recording.Recorder({str(path)!r}, model, flush_every=10)
        for _ in range(100):
            mujoco.mj_step(model, data)
            rec.record_pose(data)
        rec.flush()
        os._exit(9)
    """))
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          env=env, timeout=120, cwd=tmp_path)
    assert done.returncode == 9, done.stderr
    assert done.stdout.count("ran") == 1
    deadline = time.monotonic() + 30
    rows: Counter[str] = Counter()
    while time.monotonic() < deadline:  # the orphaned writer finishes on its own
        try:
            rows = _rows(path)
            if rows["box"] >= 90:
                break
        except Exception:  # still being written
            pass
        time.sleep(0.2)
    assert rows["box"] >= 90  # (nearly) every sample: the box falls
    _, positions = body_column(pose_chunks(path), "box", "Transform3D:translation")
    assert positions and np.isfinite(positions[0][0]).all()


def _session(path: Path, model: mujoco.MjModel) -> recording_writer.Session:
    return recording_writer.Session(str(path), model, "test", None, (), None, None, False)


def test_a_pose_batch_reads_back_as_sent(tmp_path: Path) -> None:
    """A batch is one chunk on the bodies' entity, in time order: for each sample, a row for
    each body whose pose changed cell, naming the body's frame, quaternions as xyzw."""
    model = mujoco.MjModel.from_xml_string(TINY.replace(
        "</worldbody>", '<body name="other" pos="1 0 0.5"><freejoint/>'
        '<geom type="sphere" size="0.05"/></body></worldbody>'))
    session = _session(tmp_path / "batch.rrd", model)
    assert session.bodies == [1, 2] and session.frames == ["box", "other"]
    rng = np.random.default_rng(3)
    rows = 12
    pos = rng.uniform(-1, 1, (rows, model.nbody, 3)).astype(np.float32)  # every body is sent
    quat = rng.uniform(-1, 1, (rows, model.nbody, 4)).astype(np.float32)
    pos[4:8, 2], quat[4:8, 2] = pos[3, 2], quat[3, 2]  # the second body rests a while
    times = np.arange(rows) * 0.05 + 1.0
    sent = []
    send = session.rec.send_columns

    def kept_send(entity: str, *, indexes: list, columns: list) -> None:
        sent.append((entity, indexes, columns))
        send(entity, indexes=indexes, columns=columns)

    session.rec.send_columns = kept_send  # type: ignore[method-assign]
    session.poses(pos, quat, times)
    session.close()
    assert session.rows == rows + rows - 4
    # one send, its rows in time order (Rerun need not sort them: see `Session.poses`)
    (entity, indexes, columns), = sent
    assert entity == "world/bodies"
    nanos = indexes[0].as_arrow_array().cast("int64").to_pylist()
    assert nanos == sorted(nanos) and len(nanos) == session.rows
    frames = [f[0] for f in columns[2].as_arrow_array().to_pylist()]
    assert frames[:2] == ["box", "other"] and frames[8:12] == ["box"] * 4  # other at rest
    chunks = pose_chunks(tmp_path / "batch.rrd")
    assert len(chunks) == 1
    for body, frame in zip(session.bodies, session.frames, strict=True):
        kept = np.arange(rows) if body == 1 else np.r_[0:4, 8:rows]
        got_times, got_pos = body_column(chunks, frame, "Transform3D:translation")
        _, got_quat = body_column(chunks, frame, "Transform3D:quaternion")
        assert got_times == pytest.approx(list(times[kept]))
        np.testing.assert_array_equal(np.array([r[0] for r in got_pos]), pos[kept, body])
        np.testing.assert_array_equal(np.array([r[0] for r in got_quat]),
                                      quat[kept, body][:, [1, 2, 3, 0]])


def _scripted(messages: list[tuple], pending_seen: list[int]) -> tuple:
    """A receive that hands out `messages`, and a `waiting` that says whether more are left
    (recording how many were left each time it was asked)."""
    queue = list(messages)

    def receive() -> tuple | None:
        return queue.pop(0) if queue else None

    def waiting() -> bool:
        pending_seen.append(len(queue))
        return bool(queue)

    return receive, waiting


def test_a_flush_waits_for_the_messages_already_there(tmp_path: Path) -> None:
    """A checkpoint's flush runs once nothing else is waiting, its answer after the messages
    that were; a close makes it needless and answers it too."""
    model = mujoco.MjModel.from_xml_string(TINY)
    log = ("log", 1, 0.0, "log", "TextLog", {"text": "x"})
    answers: list[tuple] = []
    flushes: list[int] = []
    original = recording_writer.Session.flush
    try:
        recording_writer.Session.flush = lambda self: flushes.append(1)  # type: ignore[method-assign]
        receive, waiting = _scripted(
            [("open", 1, str(tmp_path / "f.rrd"), model, "t", None, (), None, None, False),
             ("flush", 1, 1), log, log, ("flush", 1, 2), ("close", 1)], [])
        recording_writer.serve(receive, answers.append, waiting)
    finally:
        recording_writer.Session.flush = original  # type: ignore[method-assign]
    assert flushes == []  # the close wrote everything: no flush of its own
    assert answers == [("flushed", 1, 2), ("closed", 1, 0, None)]  # the latest checkpoint
    answers.clear()
    receive, waiting = _scripted(  # nothing else waiting: flushed at once
        [("open", 2, str(tmp_path / "g.rrd"), model, "t", None, (), None, None, False),
         ("flush", 2, 1)], [])
    recording_writer.serve(receive, answers.append, waiting)
    assert answers == [("flushed", 2, 1)]


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2,
                    reason="needs two CPUs and CPU affinity")
def test_the_writer_keeps_to_one_cpu() -> None:
    """The writer and its Rerun threads share one CPU, so that the physics always has
    another: a writer on every CPU slowed a bare episode by 9-14 %, on one by 0-9 %."""
    writer = recording_writer.writer()
    assert isinstance(writer, recording_writer.ProcessWriter)
    assert len(os.sched_getaffinity(writer._process.pid)) == 1


def test_the_thread_writer_gets_copies_of_the_buffers() -> None:
    """A recorder refills its pose buffers once a batch is sent: the thread writer, which
    gets the message itself and not a pickle, must hold copies."""
    buffer, pixels = np.zeros((4, 3)), np.zeros((2, 2, 3), np.uint8)
    message = ("poses", 1, buffer[:2], {"pixels": pixels, "quality": 80}, "text")
    detached = recording_writer._detached(message)
    logs = recording_writer._detached(("logs", 1, [(0.5, "camera/image", "image",
                                                    {"pixels": pixels, "quality": 60})]))
    buffer[:], pixels[:] = 1, 7
    assert not detached[2].any() and not detached[3]["pixels"].any()
    assert detached[3]["quality"] == 80 and detached[4] == "text"
    assert not logs[2][0][3]["pixels"].any()  # in a batch of logs too


def test_arrays_travel_as_frames_of_their_own() -> None:
    """A message's arrays (in dicts too, empty ones too) leave it as frames written from
    their memory and come back in order, with their shapes and dtypes."""
    message = ("poses", 3, np.arange(12, dtype=np.float32).reshape(2, 2, 3),
               {"arrays": {"a": np.zeros((0, 3)), "b": np.arange(5, dtype=np.int32)[::2]},
                "n": 4}, "text")
    head, arrays = recording_writer._without_arrays(message)
    assert not any(isinstance(v, np.ndarray) for v in head) and len(arrays) == 3
    frames = iter([a.tobytes() for a in arrays])
    back = recording_writer._with_arrays(head, lambda: next(frames))
    np.testing.assert_array_equal(back[2], message[2])
    assert back[2].dtype == np.float32 and back[3]["n"] == 4 and back[4] == "text"
    assert back[3]["arrays"]["a"].shape == (0, 3)
    np.testing.assert_array_equal(back[3]["arrays"]["b"], [0, 2, 4])


def test_without_rerun_s_blueprint_calls_the_plain_save_writes_the_blueprint(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The writer builds the blueprint's stream itself (without log_time) with calls Rerun
    does not promise; where they fail, Rerun's plain `save` still puts the layout in the
    file (with log_time)."""
    def missing(*args: Any) -> None:
        raise AttributeError("no such call in this Rerun")

    model = mujoco.MjModel.from_xml_string(TINY)
    indexes = {}
    for name in ("own", "plain"):
        if name == "plain":
            monkeypatch.setattr(recording_writer, "_blueprint_storage", missing)
        path = tmp_path / f"{name}.rrd"
        session = _session(path, model)
        session.close()
        reader = rr.chunk.RrdReader(path)
        names: set[str] = set()
        for chunk in reader.stream(store=reader.blueprints()[0]):
            names |= set(chunk.to_record_batch().schema.names)
        assert "ViewBlueprint:space_origin" in names, name
        indexes[name] = {n for n in names if ":" not in n}
    assert indexes["own"] == {"blueprint", "rerun.controls.RowId"}
    assert indexes["plain"] == {"blueprint", "log_time", "rerun.controls.RowId"}


def test_only_messages_that_may_carry_arrays_are_walked_for_them() -> None:
    """Logs of text and lists, a pose batch's slot and a checkpoint go as they are (walking
    them cost 20-60 us a message); a camera image, a pose batch through the pipe and a
    scene have their arrays taken out as frames."""
    from scenarios.pose_arena import SlotRef

    plain = [("logs", 1, [(0.5, "log", "TextLog", {"text": "a", "level": "INFO"}),
                          (0.5, "symbolic/cells", "Boxes3D", {"centers": [[0.5, 0.5, 0.5]]})]),
             ("poses", 1, SlotRef(0, 4, 3, 2)), ("flush", 1, 3), ("close", 1)]
    for message in plain:
        head, arrays = recording_writer._without_arrays(message)
        assert head is message and arrays == []
    pixels = np.zeros((2, 2, 3), np.uint8)
    framed = [("logs", 1, [(0.5, "log", "TextLog", {"text": "a", "level": "INFO"}),
                           (0.5, "camera/image", "image", {"pixels": pixels, "quality": 80})]),
              ("poses", 1, np.zeros((2, 3)), np.zeros(2)),
              ("open", 1, "x.rrd", {"arrays": {"body_pos": np.zeros((2, 3))}})]
    for message, count in zip(framed, (1, 2, 1), strict=True):
        _, arrays = recording_writer._without_arrays(message)
        assert len(arrays) == count, message[0]


def test_a_scene_model_draws_as_its_model_does() -> None:
    """The writer draws a `SceneModel` (what recorders send) as it would the MuJoCo model."""
    from scenarios.recording_scene import (
        SceneModel,
        body_shapes,
        moving_bodies,
        name_of,
        scene_shapes,
    )

    model = mujoco.MjModel.from_xml_path(str(ROOT / "assets" / "scene.xml"))
    scene = SceneModel(**SceneModel.of(model).fields())
    assert moving_bodies(scene) == moving_bodies(model)
    assert [name_of(scene, "body", b) for b in range(model.nbody)] == \
        [name_of(model, "body", b) for b in range(model.nbody)]
    def described(shapes: list) -> list[tuple]:
        return [(s.geom, s.body, s.pos, s.quat_wxyz, s.kind, s.size, s.color, s.center,
                 None if s.mesh is None else (s.mesh[0].tolist(), s.mesh[1].tolist()))
                for s in shapes]

    drawn = described(scene_shapes(scene))
    assert drawn == described(scene_shapes(model))
    assert len(drawn) > 20
    assert [b.entity for b in body_shapes(scene)] == [b.entity for b in body_shapes(model)]
    with pytest.raises(AttributeError, match="no 'jnt_range'"):
        _ = scene.jnt_range


def _static_rows(path: Path) -> dict[tuple[str, str], list]:
    """Every static component's values, by entity and column (row ids left out)."""
    rows = {}
    for chunk in rr.chunk.RrdReader(path).stream():
        if chunk.is_static and not chunk.entity_path.startswith("/__properties"):
            batch = chunk.to_record_batch()
            for name in batch.schema.names:
                if "RowId" not in name:
                    rows[(chunk.entity_path, name)] = batch.column(name).to_pylist()
    return rows


def test_a_scene_drawn_before_is_sent_as_the_same_chunks(tmp_path: Path) -> None:
    """A second recording of a scene reuses the static chunks the first built, and its file
    holds the same static data; other goals, or another scene, build their own."""
    recording_writer._STATIC_CHUNKS.clear()
    model = mujoco.MjModel.from_xml_string(TINY)
    recording_writer.Session(str(tmp_path / "a.rrd"), model, "t", None, ("T", "L"), "T",
                             None, False).close()
    assert len(recording_writer._STATIC_CHUNKS) == 1
    cached = next(iter(recording_writer._STATIC_CHUNKS.values()))
    scene = SceneModel.of(model).fields()  # as recorders send it
    recording_writer.Session(str(tmp_path / "b.rrd"), scene, "t", None, ("T", "L"), "T",
                             None, False).close()
    assert len(recording_writer._STATIC_CHUNKS) == 1
    assert next(iter(recording_writer._STATIC_CHUNKS.values())) is cached
    first = _static_rows(tmp_path / "a.rrd")
    assert first == _static_rows(tmp_path / "b.rrd")
    assert ("/world/bodies/box", "Boxes3D:half_sizes") in first
    assert ("/belief/r3/T", "SeriesLines:names") in first
    recording_writer.Session(str(tmp_path / "c.rrd"), model, "t", None, ("T",), "T", None,
                             False).close()
    moved = mujoco.MjModel.from_xml_string(TINY.replace("0.05 0.05 0.05", "0.05 0.05 0.06"))
    recording_writer.Session(str(tmp_path / "d.rrd"), moved, "t", None, ("T", "L"), "T",
                             None, False).close()
    assert len(recording_writer._STATIC_CHUNKS) == 3
    assert ("/belief/r3/L", "SeriesLines:names") not in _static_rows(tmp_path / "c.rrd")
    box = _static_rows(tmp_path / "d.rrd")[("/world/bodies/box", "Boxes3D:half_sizes")]
    assert np.allclose(box, [[[0.05, 0.05, 0.06]]])


def _wakeups(pid: int) -> int:
    """Voluntary context switches of every thread of a process so far (Linux)."""
    total = 0
    for task in Path(f"/proc/{pid}/task").iterdir():
        with contextlib.suppress(OSError):
            status = (task / "status").read_text()
            total += int(status.split("voluntary_ctxt_switches:")[1].split()[0])
    return total


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads Linux's /proc")
def test_an_idle_writer_stays_asleep(tmp_path: Path) -> None:
    """Once its recordings are closed the writer does not wake: each wake-up of its CPU slows
    the physics on the other one, and Rerun's stream threads, which outlive their streams,
    ticked five times a second each with Rerun's default batching."""
    for name in ("a.rrd", "b.rrd", "c.rrd"):
        _record(tmp_path / name, steps=40)
    pid = recording_writer.writer()._process.pid
    time.sleep(0.3)  # the last close's stragglers
    before = _wakeups(pid)
    time.sleep(1.0)
    assert _wakeups(pid) - before <= 2


def _threads(pid: int) -> int:
    return len(list(Path(f"/proc/{pid}/task").iterdir()))


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads Linux's /proc")
def test_closed_recordings_leave_no_threads_behind(tmp_path: Path) -> None:
    """Rerun keeps a dropped stream's threads (and its buffers) until asked to let them go,
    and its blueprint streams until they are disconnected: 4 threads and 2.2 MB a recording,
    for as long as the writer runs (a sweep's worker writes hundreds)."""
    _record(tmp_path / "first.rrd", steps=40)
    pid = recording_writer.writer()._process.pid
    baseline = _threads(pid)
    for i in range(4):
        _record(tmp_path / f"{i}.rrd", steps=40)
    deadline = time.monotonic() + 5.0
    while _threads(pid) > baseline and time.monotonic() < deadline:
        time.sleep(0.05)  # freed after the close's answer
    assert _threads(pid) <= baseline
    assert recording_writer.writer()._process.pid == pid  # the same writer all along
    reader = rr.chunk.RrdReader(tmp_path / "3.rrd")  # its blueprint saved before it was let go
    entities = {chunk.entity_path for chunk in reader.stream(store=reader.blueprints()[0])}
    assert "/viewport" in entities and any(e.startswith("/view/") for e in entities)


def test_a_failure_to_free_streams_fails_no_recording(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """Freeing the closed streams comes after the close's answer, and its failure reaches no
    recording: the next one opens and closes as before."""
    from rerun import bindings

    calls: list[int] = []

    def failing() -> None:
        calls.append(1)
        raise RuntimeError("cannot free")

    monkeypatch.setattr(bindings, "flush_and_cleanup_orphaned_recordings", failing)
    model = mujoco.MjModel.from_xml_string(TINY)
    answers: list[tuple] = []
    receive, waiting = _scripted(
        [("open", 1, str(tmp_path / "a.rrd"), model, "t", None, (), None, None, False),
         ("close", 1),
         ("open", 2, str(tmp_path / "b.rrd"), model, "t", None, (), None, None, False),
         ("close", 2)], [])
    recording_writer.serve(receive, answers.append, waiting)
    assert answers == [("closed", 1, 0, None), ("closed", 2, 0, None)]
    assert calls == [1, 1]  # tried after each close
    assert (tmp_path / "b.rrd").stat().st_size > 0


class _Capture(recording_writer.Writer):
    """A writer that keeps what it is handed, one list per `send_all`, and answers."""

    def __init__(self) -> None:
        super().__init__()
        self.writes: list[list[tuple]] = []
        self._queue: list[tuple] = []

    def _put_all(self, messages: Sequence[tuple]) -> None:
        self.writes.append(list(messages))
        for m in messages:
            if m[0] == "flush":
                self._queue.append(("flushed", m[1], m[2]))
            if m[0] == "close":
                self._queue.append(("closed", m[1], 0, None))

    def _get(self, timeout: float) -> tuple | None:
        return self._queue.pop(0) if self._queue else None

    alive = True

    def stop(self) -> None:
        pass


def test_logs_go_with_the_next_message(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Logs wait for the next pose batch, checkpoint or close and go in the same write, as
    do the samples a checkpoint or close sends; a camera image goes at once (its buffer is
    the video's, reused for the next frame)."""
    capture = _Capture()
    monkeypatch.setattr(recording, "writer", lambda: capture)
    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    rec = recording.Recorder(tmp_path / "c.rrd", model, goals=["T"], flush_every=4)
    rec.log_event("one")
    rec.log_beliefs({"T": 0.5}, {"T": 0.7})
    assert len(capture.writes) == 1  # the open only
    for _ in range(4):
        mujoco.mj_step(model, data)
        rec.record_pose(data)
    logs, poses = capture.writes[-1]
    assert logs[0] == "logs" and [e[1] for e in logs[2]] == ["log", "belief/r1/T", "belief/r3/T"]
    assert poses[0] == "poses"
    rec.log_image(np.zeros((4, 4, 3), np.uint8))
    assert [m[0] for m in capture.writes[-1]] == ["logs"]
    # a checkpoint's samples, the logs before it and the checkpoint: one write
    mujoco.mj_step(model, data)
    rec.record_pose(data)
    rec.log_event("turn done")
    rec.checkpoint()
    assert [m[0] for m in capture.writes[-1]] == ["logs", "poses", "flush"]
    assert len(capture.writes[-1][1][2]) == 1  # the one sample since the last batch
    rec.checkpoint()  # nothing new: the checkpoint alone
    assert [m[0] for m in capture.writes[-1]] == ["flush"]
    mujoco.mj_step(model, data)
    rec.record_pose(data)
    rec.log_event("last")
    rec.close()
    assert [m[0] for m in capture.writes[-1]] == ["logs", "poses", "close"]
    assert rec.sample_count == 6


def test_messages_in_one_write_read_back_in_order() -> None:
    """The process writer's single `writev` frames messages as the writer's `recv` and
    `recv_bytes` read them: heads, then each array's frame, message after message."""
    read_end, write_end = os.pipe()
    writer = recording_writer.ProcessWriter.__new__(recording_writer.ProcessWriter)
    writer._inbox = multiprocessing.connection.Connection(write_end, readable=False)
    writer._sending = threading.Lock()
    inbox = multiprocessing.connection.Connection(read_end, writable=False)
    pose = np.arange(24, dtype=np.float32).reshape(2, 3, 4)
    image = np.full((3, 2, 3), 9, np.uint8)
    messages = [("logs", 4, [(0.1, "log", "TextLog", {"text": "a"}),
                             (0.2, "camera/image", "image", {"pixels": image, "quality": 5})]),
                ("poses", 4, pose, np.zeros((0, 3)), np.array([0.5, 1.0])),
                ("close", 4)]
    writer._put_all(messages)
    got = [recording_writer._with_arrays(inbox.recv(), inbox.recv_bytes) for _ in messages]
    assert got[0][2][0] == (0.1, "log", "TextLog", {"text": "a"})
    np.testing.assert_array_equal(got[0][2][1][3]["pixels"], image)
    np.testing.assert_array_equal(got[1][2], pose)
    assert got[1][3].shape == (0, 3) and got[2] == ("close", 4)
    writer._inbox.close()
    inbox.close()


POSED = """
<mujoco>
  <worldbody>
    <body name="b" pos="0.1 0.2 0.3" euler="0.3 0.2 0.1"><freejoint/>
      <geom name="box" type="box" size="0.02 0.01 0.03" pos="0.05 0 0.02" euler="0.5 0 0"/>
      <geom name="ball" type="ellipsoid" size="0.02 0.01 0.015" pos="0 -0.04 0"
            euler="0 0 0.4" rgba="0.2 0.9 0.2 1"/>
      <geom name="stick" type="capsule" size="0.01 0.04" pos="0 0.03 0" euler="0 0.7 0"/>
      <geom name="can" type="cylinder" size="0.015 0.02" pos="0 0 -0.05" euler="0.2 0.3 0"/>
      <geom name="cap" type="cylinder" size="0.01 0.01" pos="0.03 0 -0.05"
            rgba="0.9 0.1 0.1 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def _pylist(batch: Any) -> np.ndarray:
    return np.asarray(batch.as_arrow_array().to_pylist(), dtype=float)


def test_a_body_s_geoms_are_posed_in_its_frame_as_mujoco_places_them() -> None:
    """Composed with the body's pose, each drawn instance lies where MuJoCo puts its geom: a
    box's and an ellipsoid's centre and axes, a capsule's two ends, a cylinder's vertices."""
    from scenarios.recording_scene import _rotation, body_shapes

    model = mujoco.MjModel.from_xml_string(POSED)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    body = model.body("b").id
    shapes = body_shapes(model)
    assert [s.entity for s in shapes] == ["world/bodies/b"]
    boxes, ellipsoids, capsules, mesh = shapes[0].archetypes
    b_pos, b_rot = data.xpos[body], data.xmat[body].reshape(3, 3)

    def world(points: np.ndarray) -> np.ndarray:
        return np.asarray(points) @ b_rot.T + b_pos

    def rotation(xyzw: np.ndarray) -> np.ndarray:
        x, y, z, w = xyzw
        return b_rot @ _rotation((w, x, y, z))

    for archetype, geom, centers in ((boxes, "box", "centers"), (ellipsoids, "ball", "centers")):
        g = model.geom(geom).id
        np.testing.assert_allclose(world(_pylist(getattr(archetype, centers)))[0],
                                   data.geom_xpos[g], atol=1e-9)
        np.testing.assert_allclose(rotation(_pylist(archetype.quaternions)[0]),
                                   data.geom_xmat[g].reshape(3, 3), atol=1e-9)
    g = model.geom("stick").id
    start = world(_pylist(capsules.translations))[0]
    axis = rotation(_pylist(capsules.quaternions)[0])[:, 2]
    end = start + axis * _pylist(capsules.lengths)[0]
    half = model.geom_size[g][1] * data.geom_xmat[g].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(start, data.geom_xpos[g] - half, atol=1e-9)
    np.testing.assert_allclose(end, data.geom_xpos[g] + half, atol=1e-9)
    # two cylinders in one mesh: the first 50 vertices the can, the rest the cap, whose
    # colours differ (so per vertex)
    vertices = world(_pylist(mesh.vertex_positions))
    for geom, part in (("can", vertices[:50]), ("cap", vertices[50:])):
        g = model.geom(geom).id
        local = (part - data.geom_xpos[g]) @ data.geom_xmat[g].reshape(3, 3)  # geom frame
        size = model.geom_size[g]
        assert np.hypot(local[:, 0], local[:, 1]).max() == pytest.approx(size[0], abs=1e-6)
        np.testing.assert_allclose(np.abs(local[:, 2]).max(), size[1], atol=1e-6)  # float32
    assert mesh.albedo_factor is None and len(_pylist(mesh.vertex_colors)) == 100


DEFAULT_POSED = """
<mujoco>
  <worldbody>
    <body name="plain" pos="0.1 0 0.1"><freejoint/>
      <geom type="box" size="0.02 0.02 0.02"/>
    </body>
    <body name="mixed" pos="0.3 0 0.1"><freejoint/>
      <geom type="box" size="0.02 0.02 0.02"/>
      <geom type="box" size="0.01 0.01 0.01" pos="0 0 0.03" euler="0 0 0.5"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_geoms_at_their_body_s_origin_and_unrotated_leave_the_defaults_out() -> None:
    """A body whose boxes all sit at its origin, unrotated, logs neither centres nor
    quaternions (Rerun's defaults, and two fewer components in the file's footer); where one
    of its boxes is moved or turned, every box has both."""
    from scenarios.recording_scene import body_shapes

    model = mujoco.MjModel.from_xml_string(DEFAULT_POSED)
    boxes = {s.entity: s.archetypes[0] for s in body_shapes(model)}
    plain, mixed = boxes["world/bodies/plain"], boxes["world/bodies/mixed"]
    assert plain.centers is None and plain.quaternions is None
    np.testing.assert_allclose(_pylist(mixed.centers), [[0, 0, 0], [0, 0, 0.03]], atol=1e-12)
    assert len(_pylist(mixed.quaternions)) == 2
