"""The process that writes .rrd files: every Rerun call of a recording runs here.

The Rerun SDK's Python (building archetypes, converting columns) holds the GIL, and the
physics loop needs the GIL back after every `mj_step` (which releases it): on a writer thread
each millisecond of it stalls the physics for as long (measured: a recording cost 1.28x a bare
episode with the writer thread, 1.04x with its work dropped). So the episode's process sends
plain data (numpy arrays, strings) through a pipe, and pose batches through memory both map
(`scenarios.pose_arena`), to one writer process, which keeps one
`RecordingStream` per open recording (a session) and answers checkpoints and closes.

One writer process serves every recorder of its parent, started with the first one; where a
process may not have children (a daemonic worker) the same sessions run on a thread instead.
If the parent dies, the writer reads the end of its pipe, closes every file it holds (a killed
episode keeps all it sent) and exits; it ignores SIGINT, which the parent handles.
"""

from __future__ import annotations

import atexit
import contextlib
import gc
import itertools
import mmap
import multiprocessing
import multiprocessing.connection
import os
import pickle
import queue
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np

from scenarios.kinematics import Kinematics
from scenarios.pose_arena import Arena, PoseSlot, SlotRef, read_slot, release_slot
from scenarios.recording_scene import (
    BELIEF,
    BELIEF_MARKERS,
    BODIES,
    CHECKPOINT_TIMEOUT_S,
    POSE_TOL_M,
    QUAT_TOL,
    STATUS,
    SYMBOLIC,
    SYMBOLIC_STYLES,
    TIMELINE,
    WORLD,
    SceneModel,
    belief_color,
    body_frame,
    body_shapes,
    default_blueprint,
    moving_bodies,
    name_of,
    static_world_pose,
)

PIPE_BYTES = 1 << 20
"""The pipe's kernel buffer (Linux allows 1 MiB unprivileged): a turn's pose batch (~0.5 MB)
goes in without waiting for the writer to read."""
BATCHER_TICK_S = 3600.0
"""Rerun's batcher flushes on this tick (its default: 0.2 s), besides our checkpoints and the
close. Each tick wakes the writer's CPU, which slows the physics on the other one (a process
that only woke every 5 ms slowed a bare episode by 1-4 %), and Rerun keeps a finished stream's
batcher thread alive, ticking, for as long as the writer runs: after 3 recordings the idle
writer woke 15 times a second, with this tick not at all."""
IOV_MAX = 1024
"""Buffers one `writev` takes (Linux's limit)."""
STATIC_SCENES_KEPT = 8
"""Scenes whose static chunks a writer keeps (a sweep draws one or two: a gripper each)."""
CLOSE_TIMEOUT_S = 120.0
"""How long `close` waits for the writer to finish a file (it is usually milliseconds)."""
EXIT_TIMEOUT_S = 5.0
"""How long the parent waits, at its exit, for the writer to close its files."""


LOGGED_KINDS = frozenset({"TextLog", "Scalars", "Boxes3D", "Points3D", "TextDocument", "image"})
"""The archetypes `Session.log` builds (Rerun class names; "image" is a JPEG-compressed
Image)."""


class WriterError(RuntimeError):
    """The writer failed on a recording, or exited."""


# -- the writer's side ---------------------------------------------------------------------


class _Prebuilt:
    """An Arrow array already built, as ``send_columns`` takes an index column (`key`: the
    timeline's name) or a component column (`key`: its descriptor)."""

    def __init__(self, key: Any, values: Any) -> None:
        self._key, self._values = key, values

    def timeline_name(self) -> Any:
        return self._key

    def component_descriptor(self) -> Any:
        return self._key

    def as_arrow_array(self) -> Any:
        return self._values


_STATIC_CHUNKS: dict[tuple[Any, ...], list[Any]] = {}
"""This writer's static chunks by scene and goals: a recording of a scene drawn before sends
the same chunks again (drawing the corrigibility scene cost the writer 15.7 ms of CPU a
recording, of which building the archetypes and logging them was ~11 ms)."""
_KINEMATICS: dict[bytes, Kinematics] = {}
"""This writer's kinematic trees by scene (building one cost ~5 ms of CPU a recording)."""


def _kept(cache: dict[Any, Any], key: Any, make: Callable[[], Any]) -> Any:
    """`cache[key]`, made first if missing; the cache keeps the `STATIC_SCENES_KEPT` latest."""
    if key not in cache:
        if len(cache) >= STATIC_SCENES_KEPT:
            cache.pop(next(iter(cache)))  # the oldest
        cache[key] = make()
    return cache[key]


def _static_chunk(entity: str, *archetypes: Any) -> Any:
    """One static row of `archetypes` on `entity`, as a chunk that any stream can be sent."""
    import rerun as rr

    columns = [batch.partition([len(batch.as_arrow_array())])
               for archetype in archetypes for batch in archetype.as_component_batches()]
    return rr.chunk.Chunk.from_columns(entity, indexes=[], columns=columns)


def _blueprint_storage(application_id: str, blueprint: Any) -> tuple[Any, Any]:
    """The blueprint's stream and its data, encoded as Rerun's `save` encodes it (the same
    calls, which Rerun does not promise), but without the writer's wall clock (`log_time`).
    The stream is to be disconnected once its data is saved (before, the data is lost)."""
    from rerun import bindings
    from rerun.recording_stream import RecordingStream

    stream = RecordingStream._from_native(bindings.new_blueprint(
        application_id=application_id, make_default=False, make_thread_default=False,
        default_enabled=True))
    stream.set_log_time_enabled(False)
    stream.set_time("blueprint", sequence=0)  # as Rerun's own blueprints are
    blueprint.to_blueprint()._log_to_stream(stream)
    return stream, stream.memory_recording().storage


def _save(rec: Any, path: str, application_id: str, blueprint: Any) -> None:
    """`rec.save(path, default_blueprint=blueprint)`, the blueprint's stream without
    `log_time`, as the recording's (`_blueprint_storage`): a column for each of the
    blueprint's 25 entities, which cost the close 0.6 ms of its footer (2.27 -> 1.65 ms for
    the blueprint alone) and the file 10 KB. Where this Rerun lacks the calls it takes,
    the plain `save`.

    The blueprint's stream is disconnected after, so that `release_streams` can free it
    (Rerun's own `save` leaves its blueprint stream connected, 2 threads a recording)."""
    from rerun import bindings

    try:
        stream, storage = _blueprint_storage(application_id, blueprint)
    except (ImportError, AttributeError, TypeError):
        rec.save(path, default_blueprint=blueprint)
        return
    bindings.save(path=path, default_blueprint=storage, recording=rec.to_native(),
                  write_footer=True)
    stream.disconnect()


class Session:
    """One recording: its stream, the bodies' last written pose cells, its row count."""

    def __init__(self, path: str, model: Any, application_id: str, recording_id: str | None,
                 goals: Sequence[str], true_goal: str | None,
                 scene_eye: tuple[Sequence[float], Sequence[float]] | None,
                 camera: bool) -> None:
        """`model`: a MuJoCo model, or the `SceneModel.fields` of one (as recorders send)."""
        import rerun as rr

        self.rr = rr
        model = self.model = SceneModel(**model) if isinstance(model, dict) else model
        self.goals, self.true_goal = tuple(goals), true_goal
        self.bodies = moving_bodies(model)
        self._columns = np.asarray(self.bodies, dtype=np.intp)  # of a batch's every-body rows
        self.frames = [body_frame(name_of(model, "body", b)) for b in self.bodies]
        self._frame_array: Any = None  # the frames as an Arrow array, made at the first batch
        scene = model if isinstance(model, SceneModel) else SceneModel.of(model)
        self._digest = scene.digest()
        self.kinematics = _kept(_KINEMATICS, self._digest, lambda: Kinematics(model))
        self.last_cells = np.full((len(self.bodies), 7), np.nan)  # NaN: unlike any sample
        self.rows = 0
        self._pose_descriptors: tuple[Any, Any, Any] | None = None
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id,
                                      batcher_config=rr.ChunkBatcherConfig(
                                          flush_tick=BATCHER_TICK_S))
        # sim_time only: the writer's wall clock (Rerun's log_time) means nothing to a reader,
        # and its columns were a third of the file's footer (which closing the file computes)
        self.rec.set_log_time_enabled(False)
        _save(self.rec, path, application_id,
              default_blueprint(self.goals, scene_eye, camera))
        self._log_static_scene()

    def _log_static_scene(self) -> None:
        key = (self._digest, self.goals, self.true_goal)
        chunks = _kept(_STATIC_CHUNKS, key, self._static_chunks)
        self.rr.send_chunks(chunks, recording=self.rec)

    def _static_chunks(self) -> list[Any]:
        """The world's axes, the geoms in their bodies' frames (a moving body's named: its
        poses set that frame), the poses of the bodies that never move, the symbolic view's and
        the status panel's styles, and the belief series' styles."""
        rr, model = self.rr, self.model
        chunks = [_static_chunk(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP)]
        drawn = {shapes.body: shapes for shapes in body_shapes(model)}
        frame_of = dict(zip(self.bodies, self.frames, strict=True))  # the moving bodies'
        for body in range(model.nbody):
            shapes = drawn.get(body)
            archetypes = shapes.archetypes if shapes is not None else ()
            if body in frame_of:
                archetypes = (rr.CoordinateFrame(frame=frame_of[body]), *archetypes)
            elif body > 0:  # its pose: model poses composed upwards
                pos, quat = static_world_pose(model, body)
                archetypes = (rr.Transform3D(translation=pos, quaternion=quat), *archetypes)
            if archetypes:
                chunks.append(_static_chunk(f"{BODIES}/{name_of(model, 'body', body)}",
                                            *archetypes))
        for name, (kind, style) in SYMBOLIC_STYLES.items():
            chunks.append(_static_chunk(f"{SYMBOLIC}/{name}",
                                        getattr(rr, kind).from_fields(**style)))
        chunks.append(_static_chunk(STATUS, rr.TextDocument.from_fields(
            media_type="text/markdown")))
        for level in ("r1", "r3"):
            for i, goal in enumerate(self.goals):
                mark = " (true goal)" if goal == self.true_goal else ""
                name, color = f"{level.upper()} b({goal}){mark}", belief_color(level, i)
                chunks.append(_static_chunk(
                    f"{BELIEF}/{level}/{goal}",
                    rr.SeriesLines(names=[name], colors=[color], widths=[2.0],
                                   interpolation_mode="StepAfter"),
                    rr.SeriesPoints(names=[name], colors=[color],
                                    markers=[BELIEF_MARKERS[level]], marker_sizes=[4.0])))
        return chunks

    def moved(self, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """(rows, bodies): whether each sample is written for each body.

        Poses are compared on a grid of `POSE_TOL_M` (and `QUAT_TOL` for quaternions): a row
        is written when a body's pose changes grid cell, so the pose the viewer holds is never
        more than one cell from the true one, and a body at rest writes nothing.
        """
        cells = np.concatenate([np.floor(pos / POSE_TOL_M), np.floor(quat / QUAT_TOL)], axis=2)
        previous = np.concatenate([self.last_cells[None], cells[:-1]], axis=0)
        self.last_cells = cells[-1]
        return (cells != previous).any(axis=2)

    def samples(self, rows: np.ndarray, times: np.ndarray) -> None:
        """A batch of physics samples (`Recorder` rows: qpos, mocap positions, mocap
        quaternions): the bodies' poses worked out here (`scenarios.kinematics`), then
        written as by `poses`."""
        pos, quat = self.kinematics.sample_poses(rows)
        self.poses(pos, quat, times)

    def poses(self, pos: np.ndarray, quat: np.ndarray, times: np.ndarray) -> None:
        """A batch of body poses (rows, every body, 3 | 4): one ``send_columns`` on `BODIES`,
        a row for each body that moved at each sample, in time order, its `child_frame` the
        body's frame (`body_frame`).

        One chunk a batch, not one per moving body: over corrigibility episodes (six
        alternating rounds of 8) the writer's CPU went from 65 to 55 ms a recording, the file
        from 1,072 to 920 KB (its footer lists every chunk and every entity's columns), and
        the episode's wait for the close from 9.4 to 7.7 ms. The Arrow columns are built here
        and handed to Rerun as they are (`_Prebuilt`).
        """
        import pyarrow as pa  # here, not at the top: the recorders' process never needs it

        pos, quat = pos[:, self._columns], quat[:, self._columns]
        moved = self.moved(pos, quat)
        # sample-major: rows in time order (body-major, the same batch cost the replay's
        # writer 10 ms more CPU a recording, 35.3 against 25.5 ms in its pose batches)
        samples, bodies = np.nonzero(moved)
        count = len(samples)
        self.rows += count
        if count == 0:
            return
        translation, quaternion, child_frame = self._descriptors()
        if self._frame_array is None:
            self._frame_array = pa.array(self.frames, pa.utf8())
        nanos = (times[samples] * 1e9).astype("timedelta64[ns]")  # as TimeColumn converts
        unit = pa.array(np.arange(count + 1, dtype=np.int32))  # list offsets: 0, 1, 2, ..
        xyz = pos[samples, bodies].astype(np.float32, copy=False)
        xyzw = quat[samples, bodies][:, [1, 2, 3, 0]].astype(np.float32, copy=False)  # wxyz->
        def one_a_row(values: Any) -> Any:  # each row a list of one instance
            return pa.ListArray.from_arrays(unit, values)

        columns: list[Any] = [  # `send_columns` takes anything with these columns' methods
            _Prebuilt(translation, one_a_row(
                pa.FixedSizeListArray.from_arrays(pa.array(xyz.reshape(-1)), 3))),
            _Prebuilt(quaternion, one_a_row(
                pa.FixedSizeListArray.from_arrays(pa.array(xyzw.reshape(-1)), 4))),
            _Prebuilt(child_frame, one_a_row(self._frame_array.take(pa.array(bodies)))),
        ]
        index: list[Any] = [_Prebuilt(TIMELINE, pa.array(nanos, pa.duration("ns")))]
        self.rec.send_columns(BODIES, indexes=index, columns=columns)

    def _descriptors(self) -> tuple[Any, Any, Any]:
        """The component descriptors of Transform3D's translation, quaternion and child
        frame."""
        if self._pose_descriptors is None:
            transform = self.rr.Transform3D
            self._pose_descriptors = (transform.descriptor_translation(),
                                      transform.descriptor_quaternion(),
                                      transform.descriptor_child_frame())
        return self._pose_descriptors

    def log(self, at: float, entity: str, kind: str, payload: dict[str, Any]) -> None:
        """One archetype on `entity` at `at` seconds, built here from plain data."""
        rr = self.rr
        if kind not in LOGGED_KINDS:
            raise ValueError(f"cannot log {kind!r}: one of {sorted(LOGGED_KINDS)}")
        if kind == "image":
            archetype = rr.Image(payload["pixels"]).compress(jpeg_quality=payload["quality"])
        else:  # only the fields given: the others may be the entity's static rows
            archetype = getattr(rr, kind).from_fields(**payload)
        self.rec.set_time(TIMELINE, duration=at)
        self.rec.log(entity, archetype)

    def flush(self) -> None:
        self.rec.flush(timeout_sec=CHECKPOINT_TIMEOUT_S)

    def close(self) -> None:
        """Write what is left and the file's footer (Rerun's disconnect does both)."""
        self.rec.disconnect()




def serve(receive: Callable[[], Any], reply: Callable[[tuple[Any, ...]], None],
          waiting: Callable[[], bool] = lambda: False) -> None:
    """Run messages until the end of the input (`receive` raises EOFError or returns None).

    Messages are tuples `(op, session, *args)`: "open", "poses", "log", "logs" (a list of a
    log's arguments), "flush" (answered
    ("flushed", session, n)), "close" (answered ("closed", session, rows, error)). A session
    whose message failed answers ("failed", session, error) once and drops the rest; at the
    end of the input every open file is closed.

    A flush waits while `waiting()` says more messages are there already, and a close makes
    it needless: the answer (with the latest checkpoint's number) then comes once those are
    written too (a flush costs 1-2 ms; at an episode's end a close follows the last turn's).
    """
    sessions: dict[int, Session] = {}
    failed: dict[int, str] = {}
    due: dict[int, int] = {}  # session -> the checkpoint its deferred flush answers
    while True:
        if due and not waiting():
            for sid, n in due.items():
                if sid in sessions and sid not in failed:
                    _run(sessions, failed, sid, reply, lambda s: s.flush())
                reply(("flushed", sid, n))  # answered even after a failure: nobody waits
            due.clear()
        try:
            message = receive()
        except EOFError:
            message = None
        if message is None:
            break
        op, sid, *args = message
        if op == "flush":
            due[sid] = args[0]
            continue
        if op == "close":
            session = sessions.pop(sid, None)
            if session is not None and sid not in failed:
                _run({sid: session}, failed, sid, reply, lambda s: s.close(), quiet=True)
            if sid in due:
                reply(("flushed", sid, due.pop(sid)))
            reply(("closed", sid, session.rows if session else 0, failed.pop(sid, None)))
            del session  # its stream's last reference: the stream is Rerun's orphan now
            release_streams()  # after the answer: the recorder does not wait for this
            continue
        if sid in failed:
            continue
        if op == "open":
            try:
                sessions[sid] = Session(*args)
            except Exception as exc:  # reported to the recorder; the writer goes on
                failed[sid] = f"{type(exc).__name__}: {exc}"
                reply(("failed", sid, failed[sid]))
        elif op == "poses":
            _run(sessions, failed, sid, reply, partial(_call, "samples", tuple(args)))
        elif op in ("log", "logs"):  # "logs": [(at, entity, kind, payload), ...]
            for entry in (args,) if op == "log" else args[0]:
                if sid in failed:
                    break
                _run(sessions, failed, sid, reply, partial(_call, "log", tuple(entry)))
    for session in sessions.values():
        with contextlib.suppress(Exception):
            session.close()


def release_streams() -> None:
    """Free the native streams that no Python stream refers to any more.

    Rerun keeps a dropped stream's native half, its batcher and file threads and its buffers,
    until it is asked to let them go: after 41 corrigibility recordings a writer held 167
    threads (7 after the first) and 88 MB more memory than after the first, 4 threads and
    2.2 MB a recording (a blueprint's stream and the data's). Asking costs ~0.5 ms."""
    try:
        from rerun import bindings

        release = bindings.flush_and_cleanup_orphaned_recordings
    except (ImportError, AttributeError):  # a Rerun without the call: the leak, not a failure
        return
    with contextlib.suppress(Exception):  # nor may freeing fail the recordings still to come
        release()


def _call(method: str, args: tuple[Any, ...], session: Session) -> None:
    getattr(session, method)(*args)


def _run(sessions: dict[int, Session], failed: dict[int, str], sid: int,
         reply: Callable[[tuple[Any, ...]], None], job: Callable[[Session], None],
         quiet: bool = False) -> None:
    try:
        job(sessions[sid])
    except Exception as exc:
        failed[sid] = f"{type(exc).__name__}: {exc}"
        if not quiet:
            reply(("failed", sid, failed[sid]))


class _Frame:
    """Where a message had an array: the array's bytes follow the message as a frame of
    their own, written from the array's memory (pickling a pose batch copied it four times:
    ~220 us a batch, most of what a recording's messages cost the episode)."""

    def __init__(self, shape: tuple[int, ...], dtype: str) -> None:
        self.shape, self.dtype = shape, dtype


def _rebuild(value: Any, leaf: Callable[[Any], Any]) -> Any:
    """`value` with `leaf` applied where a message may hold an array: its own items, a
    list's or tuple's (a batch of logs), a dict's, nested dicts' (a payload, a scene's
    arrays). A dict's lists and tuples are data (a box's centres) and stay as they are:
    walking them cost the episode a call per number."""
    if type(value) in (list, tuple):
        return type(value)(_rebuild(item, leaf) for item in value)
    if isinstance(value, dict):
        return {key: _rebuild(item, leaf) if isinstance(item, dict) else leaf(item)
                for key, item in value.items()}
    return leaf(value)


def _may_hold_arrays(message: tuple[Any, ...]) -> bool:
    """Whether a message may carry arrays worth frames of their own: a scene, a pose batch
    sent through the pipe, a camera image. The others (a pose batch's `SlotRef`, logs of
    text and lists, checkpoints) are pickled as they are: walking them cost 20-60 us a
    message after a rollout (most messages come then), and an array among them would still
    pickle."""
    op = message[0]
    if op == "logs":
        return any(entry[2] == "image" for entry in message[2])
    if op == "poses":
        return not isinstance(message[2], SlotRef)
    return op == "open"


def _without_arrays(message: tuple[Any, ...]) -> tuple[tuple[Any, ...], list[np.ndarray]]:
    """The message with `_Frame`s for its arrays, and the arrays."""
    if not _may_hold_arrays(message):
        return message, []
    arrays: list[np.ndarray] = []

    def frame(value: Any) -> Any:
        if isinstance(value, np.ndarray) and not value.dtype.hasobject:  # those pickle
            arrays.append(np.ascontiguousarray(value))
            return _Frame(value.shape, value.dtype.str)
        return value

    return _rebuild(message, frame), arrays


def _with_arrays(message: tuple[Any, ...], read: Callable[[], bytes]) -> tuple[Any, ...]:
    """The message sent by `_without_arrays`, its arrays read back in order (read-only)."""
    def array(value: Any) -> Any:
        if isinstance(value, _Frame):
            return np.frombuffer(read(), dtype=value.dtype).reshape(value.shape)
        return value

    result: tuple[Any, ...] = _rebuild(message, array)
    return result


def main(argv: Sequence[str]) -> None:
    """The writer process: `python -m scenarios.recording_writer INBOX_FD OUTBOX_FD
    [ARENA_FD ARENA_BYTES]`."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # What every recording needs, imported now, while the parent builds its world (~0.5 s);
    # then the objects made so far are left out of the garbage collector's passes, which
    # were ~6 % of the writer's CPU.
    import pyarrow  # noqa: F401
    import rerun.blueprint  # noqa: F401
    import trimesh  # noqa: F401

    gc.freeze()
    inbox = multiprocessing.connection.Connection(int(argv[0]), writable=False)
    outbox = multiprocessing.connection.Connection(int(argv[1]), readable=False)

    def reply(answer: tuple[Any, ...]) -> None:
        with contextlib.suppress(OSError):  # the parent is gone: finish the files anyway
            outbox.send(answer)

    arena = mmap.mmap(int(argv[2]), int(argv[3])) if len(argv) > 3 else None
    shared = memoryview(arena) if arena is not None else None
    served: SlotRef | None = None  # the slot of the message served last: read once it returns

    def receive() -> tuple[Any, ...]:
        nonlocal served
        if served is not None and shared is not None:
            release_slot(shared, served)
            served = None
        message = _with_arrays(inbox.recv(), inbox.recv_bytes)
        if message[0] == "poses" and isinstance(message[2], SlotRef) and shared is not None:
            served = message[2]
            return (*message[:2], *read_slot(shared, served))
        return message

    serve(receive, reply, partial(inbox.poll, 0))
    outbox.close()
    # Every file is closed: skip the interpreter's and Rerun's teardown (0.27 s measured).
    os._exit(0)


# -- the recorders' side -------------------------------------------------------------------


class Writer:
    """The parent's end: sends messages, sorts the answers by session. Subclasses carry the
    messages (`_put_all`, `_get`) and own the writer (`alive`, `stop`)."""

    def __init__(self) -> None:
        self._ids = itertools.count(1)
        self._answers: dict[int, list[tuple[Any, ...]]] = {}
        self._lock = threading.Lock()

    def _put_all(self, messages: Sequence[tuple[Any, ...]]) -> None:
        """Carry messages to the writer, in order."""
        raise NotImplementedError

    def pose_slots(self, capacity: int, width: int) -> tuple[PoseSlot, PoseSlot] | None:
        """Two shared pose buffers for a recorder, if this writer shares memory (see
        `scenarios.pose_arena`); a "poses" message may then carry a `SlotRef` of one."""
        return None

    def give_slots(self, slots: tuple[PoseSlot, PoseSlot]) -> None:
        """Take back a closed recorder's slots."""

    def _get(self, timeout: float) -> tuple[Any, ...] | None:
        """The next answer, or None if none arrives within `timeout` seconds."""
        raise NotImplementedError

    @property
    def alive(self) -> bool:
        raise NotImplementedError

    @property
    def pid(self) -> int | None:
        """The writer's process id, if it is a process of its own."""
        return None

    def stop(self) -> None:
        raise NotImplementedError

    def session(self) -> int:
        sid = next(self._ids)
        self._answers[sid] = []
        return sid

    @property
    def open_sessions(self) -> int:
        """Recordings opened and not yet closed (forgotten)."""
        return len(self._answers)

    def send(self, message: tuple[Any, ...]) -> None:
        self.send_all([message])

    def send_all(self, messages: Sequence[tuple[Any, ...]]) -> None:
        """Send messages in order (in one write, where the writer is a process)."""
        try:
            self._put_all(messages)
        except OSError as exc:  # BrokenPipeError included
            raise WriterError(f"the recording writer exited: {exc}") from exc

    def wait(self, sid: int, want: Callable[[tuple[Any, ...]], bool], timeout: float
             ) -> tuple[Any, ...]:
        """Block until an answer for `sid` satisfies `want` (or one says it failed)."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while True:
                for answer in self._answers.get(sid, []):
                    if want(answer) or answer[0] == "failed":
                        return answer
                left = deadline - time.monotonic()
                if left <= 0:
                    raise WriterError(f"the recording writer did not answer in {timeout:g} s")
                if not self._drain(min(left, 0.5)) and not self.alive:
                    raise WriterError("the recording writer exited")

    def forget(self, sid: int) -> None:
        with self._lock:
            self._answers.pop(sid, None)

    def _drain(self, timeout: float) -> bool:
        """File the answers that arrive within `timeout` (at least those already there)."""
        got = False
        while (answer := self._get(timeout)) is not None:
            got, timeout = True, 0.0
            self._answers.setdefault(answer[1], []).append(answer)
        return got


class ProcessWriter(Writer):
    """The writer in a fresh interpreter (`python -m scenarios.recording_writer`): no inherited
    threads or locks, and unlike multiprocessing's spawn it does not re-run the caller's main
    script."""

    def __init__(self) -> None:
        super().__init__()
        inbox_r, inbox_w = os.pipe()
        outbox_r, outbox_w = os.pipe()
        with contextlib.suppress(OSError, AttributeError):  # a bigger buffer where allowed
            import fcntl

            fcntl.fcntl(inbox_w, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p),
                   RERUN_FLUSH_TICK_SECS=str(BATCHER_TICK_S),  # the blueprints' streams too
                   OPENBLAS_NUM_THREADS="1")  # one CPU: BLAS threads would only spin on it
        self._arena = Arena.create()
        args, fds = [str(inbox_r), str(outbox_w)], [inbox_r, outbox_w]
        if self._arena is not None:
            args += [str(self._arena.fd), str(self._arena.size)]
            fds.append(self._arena.fd)
        self._process = subprocess.Popen(
            [sys.executable, "-m", "scenarios.recording_writer", *args],
            pass_fds=fds, env=env, stdin=subprocess.DEVNULL,
            preexec_fn=partial(_writer_start, _writer_cpu()),
        )
        os.close(inbox_r)  # the writer's ends: only it holds them now, so each end sees EOF
        os.close(outbox_w)
        if self._arena is not None:
            os.close(self._arena.fd)  # both map it: the memory lives until both are gone
        self._inbox = multiprocessing.connection.Connection(inbox_w, readable=False)
        self._sending = threading.Lock()
        self._outbox = multiprocessing.connection.Connection(outbox_r, writable=False)

    def _put_all(self, messages: Sequence[tuple[Any, ...]]) -> None:
        """Every frame of every message in one `writev`, framed as `Connection.send_bytes`
        frames them (the writer reads them with `recv` and `recv_bytes`). Heads are plain
        pickles (`recv` unpickles any): they hold no handles that need multiprocessing's
        pickler, whose every call builds a pickler with copies of its tables (a small
        message's pickle cost 97 us of CPU after a pause, plain `pickle.dumps` 40 us)."""
        parts: list[Any] = []
        for message in messages:
            head, arrays = _without_arrays(message)
            for frame in (pickle.dumps(head, pickle.HIGHEST_PROTOCOL),
                          *(a.reshape(-1).view(np.uint8).data for a in arrays)):  # empty too
                parts += [struct.pack("!i", len(frame)), frame]
        views = [memoryview(p).cast("B") for p in parts]
        fd = self._inbox.fileno()
        with self._sending:  # a message's frames go together
            while views:
                written = os.writev(fd, views[:IOV_MAX])
                while views and written >= len(views[0]):
                    written -= len(views.pop(0))
                if written:
                    views[0] = views[0][written:]

    def pose_slots(self, capacity: int, width: int) -> tuple[PoseSlot, PoseSlot] | None:
        return self._arena.take(capacity, width) if self._arena is not None else None

    def give_slots(self, slots: tuple[PoseSlot, PoseSlot]) -> None:
        if self._arena is not None:
            self._arena.give(slots)

    def _get(self, timeout: float) -> tuple[Any, ...] | None:
        try:
            if self._outbox.poll(timeout):
                answer: tuple[Any, ...] = self._outbox.recv()
                return answer
        except (EOFError, OSError):
            pass
        return None

    @property
    def alive(self) -> bool:
        return self._process.poll() is None

    @property
    def pid(self) -> int | None:
        return self._process.pid

    def stop(self) -> None:
        """End the input: the writer closes its files and exits. Waits for it only while a
        recording is open (one not closed by its recorder), so that its file is finished."""
        with contextlib.suppress(OSError):
            self._inbox.close()
        if self.open_sessions:
            with contextlib.suppress(subprocess.TimeoutExpired):
                self._process.wait(EXIT_TIMEOUT_S)


def _current_cpu() -> int | None:
    """The CPU this thread runs on now (Linux: field 39 of /proc/thread-self/stat)."""
    try:
        with open("/proc/thread-self/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[36])
    except (OSError, ValueError, IndexError):
        return None


def _writer_cpu() -> int | None:
    """One CPU for the writer and all its threads: the highest allowed one this process is
    not running on now (None: one CPU only, or no affinity on this system)."""
    try:
        allowed = sorted(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return None
    others = [cpu for cpu in allowed if cpu != _current_cpu()]
    return others[-1] if len(allowed) > 1 and others else None


def _writer_start(cpu: int | None) -> None:
    """In the writer's process before it runs Python: SIGINT ignored from the start (the
    parent decides when a recording ends), and the writer held to one CPU."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if cpu is not None:
        with contextlib.suppress(OSError):
            os.sched_setaffinity(0, {cpu})


def _detached(message: tuple[Any, ...]) -> tuple[Any, ...]:
    """The message with copies of its arrays (and its payload's): a recorder reuses its
    buffers once a message is sent, as a pipe's pickle allows."""
    result: tuple[Any, ...] = _rebuild(
        message, lambda value: value.copy() if isinstance(value, np.ndarray) else value)
    return result


class ThreadWriter(Writer):
    """The same sessions on a thread of this process (where it may have no children)."""

    def __init__(self) -> None:
        super().__init__()
        self._inbox: queue.Queue[tuple[Any, ...] | None] = queue.Queue()
        self._outbox: queue.Queue[tuple[Any, ...]] = queue.Queue()
        self._thread = threading.Thread(target=serve, args=(self._inbox.get, self._outbox.put,
                                                            lambda: not self._inbox.empty()),
                                        name="rrd-writer", daemon=True)
        self._thread.start()

    def _put_all(self, messages: Sequence[tuple[Any, ...]]) -> None:
        for message in messages:
            self._inbox.put(_detached(message))

    def _get(self, timeout: float) -> tuple[Any, ...] | None:
        try:
            return self._outbox.get(timeout=timeout) if timeout > 0 else self._outbox.get_nowait()
        except queue.Empty:
            return None

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self) -> None:
        self._inbox.put(None)
        self._thread.join(EXIT_TIMEOUT_S)


_WRITER: Writer | None = None
_WRITER_PID = 0
_WRITER_LOCK = threading.Lock()


def writer() -> Writer:
    """This process's writer, started on first use (again if it exited)."""
    global _WRITER, _WRITER_PID
    with _WRITER_LOCK:
        if _WRITER is None or _WRITER_PID != os.getpid() or not _WRITER.alive:
            if multiprocessing.current_process().daemon:  # may not have children
                _WRITER = ThreadWriter()
            else:
                _WRITER = ProcessWriter()
            _WRITER_PID = os.getpid()
        return _WRITER


def prestart() -> None:
    """Start the writer now (it takes about 0.4 s to import Rerun), so that it is ready when
    the first recording opens."""
    writer()


@atexit.register
def _stop_writer() -> None:
    if _WRITER is not None and _WRITER_PID == os.getpid():
        _WRITER.stop()


if __name__ == "__main__":
    # Run as the imported module, not as __main__: the parent pickles this module's classes
    # (`_Frame`), and they must be the ones the writer's code tests for.
    from scenarios.recording_writer import main as run_writer

    run_writer(sys.argv[1:])
