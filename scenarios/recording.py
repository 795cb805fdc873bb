"""Rerun recordings of a MuJoCo episode, generic over any model.

Static scene geometry comes from the model's geoms (boxes, spheres, capsules, ellipsoids,
planes; cylinders and meshes as triangle meshes), drawn solid. Body poses are sampled at the
observer's rate (60 Hz by default) on the ``sim_time`` timeline; a body's pose is written only
when it moved since its last written pose by more than `POSE_TOL_M` / `QUAT_TOL`, so the
viewer (which holds the latest value) shows the same motion at a fraction of the rows.

The episode adds the symbolic structure (cells coloured by who placed them, each goal's
outline aligned to it), the R1/R3 beliefs over the goals as step plots held to the end, a text
panel with the symbolic state and the last decision, a log of actions and events, and camera
images. Crash safety: `checkpoint` (called at each completed turn) writes everything buffered
to the file, one checkpoint in flight at a time, so a killed run leaves a file holding every
completed turn but possibly the last.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from scenarios.recording_scene import (
    BELIEF,
    BELIEF_MARKERS,
    BODIES,
    CAMERA,
    CAMERA_JPEG_QUALITY,
    CHECKPOINT_TIMEOUT_S,
    GOAL_PANEL_GAP,
    LOG,
    OTHER_GOAL_COLOR,
    OWNER_COLORS,
    POSE_TOL_M,
    QUAT_TOL,
    STATUS,
    SYMBOLIC,
    TIMELINE,
    TRUE_GOAL_COLOR,
    WORLD,
    GoalOutline,
    align_goal,
    belief_color,
    default_blueprint,
    moving_bodies,
    name_of,
    scene_shapes,
    static_world_pose,
)


class Recorder:
    """Writes one episode's .rrd: geometry once, sampled body poses in batches, events."""

    def __init__(
        self,
        path: str | Path,
        model: Any,
        *,
        application_id: str = "ppbr-sim",
        recording_id: str | None = None,
        goals: Sequence[str] = (),
        true_goal: str | None = None,
        flush_every: int = 2048,
        scene_eye: tuple[Sequence[float], Sequence[float]] | None = None,
        camera: bool = True,
    ) -> None:
        """`flush_every`: pose samples buffered before they are sent to the file (each turn's
        checkpoint sends them too; the default, 34 s at 60 Hz, leaves that to the turns: every
        send costs the writer one Rerun call per body that moved, ~0.3 ms of Python that holds
        the GIL the physics loop needs); `camera`: the layout has a camera view (for
        `log_image`)."""
        import rerun as rr

        if flush_every < 1:
            raise ValueError(f"flush_every must be at least 1, got {flush_every}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "wb"):  # a path that cannot be written fails here, not later
            pass
        self._rr = rr
        self._model = model
        self._goals = tuple(goals)
        self._true_goal = true_goal
        self._flush_every = flush_every
        self._rec: Any = None  # made on the writer thread, by the first job
        self._bodies = moving_bodies(model)
        n = len(self._bodies)
        self._index = np.asarray(self._bodies, dtype=np.intp)
        self._entities = [f"{BODIES}/{name_of(model, 'body', b)}" for b in self._bodies]
        self._times = np.empty(flush_every, dtype=np.float64)
        self._pos = np.empty((flush_every, model.nbody, 3), dtype=np.float64)
        self._quat = np.empty((flush_every, model.nbody, 4), dtype=np.float64)
        self._data: Any = None  # the MjData last sampled, and views of its poses
        self._xpos = self._xquat = np.empty(0)
        self._last_cells = np.full((n, 7), np.nan)  # NaN: differs from any first sample
        self._jobs: queue.Queue[Callable[[], None] | None] = queue.Queue()
        self._job_error: BaseException | None = None
        self._worker = threading.Thread(target=self._work, name="rrd-writer", daemon=True)
        self._worker.start()
        self._buffered = 0
        self._samples = 0
        self._rows = 0
        self._time = 0.0
        self._beliefs: dict[str, float] = {}
        self._closed = False
        self._checkpointed = threading.Event()  # the last checkpoint has reached the file
        self._checkpointed.set()
        self._submit(partial(self._open, application_id, recording_id, scene_eye, camera))
        self._submit(self._log_static_scene)

    # -- the writer thread ------------------------------------------------------------------
    def _work(self) -> None:
        """Runs the queued jobs in order (geometry, pose batches); keeps the first failure."""
        while (job := self._jobs.get()) is not None:
            if self._job_error is None:
                try:
                    job()
                except BaseException as exc:  # reported by the next submit or by close
                    self._job_error = exc
            if self._job_error is not None:
                self._checkpointed.set()  # nothing more reaches the file: stop waiting for it

    def _submit(self, job: Callable[[], None]) -> None:
        """Run `job` on the writer thread, after the jobs before it. The heavy logging (static
        geometry, pose batches) runs there, mostly while the physics holds no GIL."""
        if self._job_error is not None:
            raise RuntimeError(f"the recording writer failed: {self._job_error}") from (
                self._job_error)
        self._jobs.put(job)

    def _open(self, application_id: str, recording_id: str | None,
              scene_eye: tuple[Sequence[float], Sequence[float]] | None, camera: bool) -> None:
        """The stream and its file, with the layout (on the writer thread: building the
        blueprint and opening the file cost milliseconds the episode need not wait for)."""
        rr = self._rr
        self._rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self._rec.save(str(self.path),
                       default_blueprint=default_blueprint(self._goals, scene_eye, camera))

    # -- static geometry -------------------------------------------------------------------
    def _log_static_scene(self) -> None:
        rr, rec = self._rr, self._rec
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for shape in scene_shapes(self._model):
            rec.log(
                shape.entity,
                rr.Transform3D(translation=shape.pos, quaternion=shape.quat_xyzw),
                shape.archetype,
                static=True,
            )
        moving = set(self._bodies)
        for body in range(1, self._model.nbody):
            if body in moving:
                continue
            pos, quat = static_world_pose(self._model, body)  # model poses composed upwards
            rec.log(
                f"{BODIES}/{name_of(self._model, 'body', body)}",
                rr.Transform3D(translation=pos, quaternion=quat),
                static=True,
            )
        for level in ("r1", "r3"):
            for i, goal in enumerate(self._goals):
                mark = " (true goal)" if goal == self._true_goal else ""
                color = belief_color(level, i)
                rec.log(
                    f"{BELIEF}/{level}/{goal}",
                    rr.SeriesLines(names=[f"{level.upper()} b({goal}){mark}"], colors=[color],
                                   widths=[2.0], interpolation_mode="StepAfter"),
                    rr.SeriesPoints(names=[f"{level.upper()} b({goal}){mark}"],
                                    colors=[color], markers=[BELIEF_MARKERS[level]],
                                    marker_sizes=[4.0]),
                    static=True,
                )

    # -- sampled body poses ---------------------------------------------------------------
    @property
    def sample_count(self) -> int:
        """Pose samples taken so far."""
        return self._samples

    @property
    def pose_rows(self) -> int:
        """Transform rows written so far (over all bodies)."""
        return self._rows

    @property
    def body_entities(self) -> list[str]:
        """Entities that get a transform whenever they move."""
        return list(self._entities)

    def record_pose(self, data: Any) -> None:
        """Sample the moving bodies' world poses at `data.time` (cheap: a copy; which bodies
        moved is worked out per batch in `flush`)."""
        row = self._buffered
        if data is not self._data:  # the arrays' views, made once (a MjData never moves them)
            self._data, self._xpos, self._xquat = data, data.xpos, data.xquat
        self._pos[row] = self._xpos  # every body: a plain copy is cheaper than picking some
        self._quat[row] = self._xquat
        self._time = self._times[row] = data.time
        self._buffered += 1
        self._samples += 1
        if self._buffered >= self._flush_every:
            self.flush()

    def _moved(self, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """(rows, bodies): whether each sample is written for each body.

        Poses are compared on a grid of `POSE_TOL_M` (and `QUAT_TOL` for quaternions): a row
        is written when a body's pose changes grid cell, so the pose the viewer holds is never
        more than one cell from the true one, and a body at rest writes nothing.
        """
        cells = np.concatenate([np.floor(pos / POSE_TOL_M), np.floor(quat / QUAT_TOL)], axis=2)
        previous = np.concatenate([self._last_cells[None], cells[:-1]], axis=0)
        self._last_cells = cells[-1]
        return (cells != previous).any(axis=2)

    def flush(self) -> None:
        """Hand the buffered poses to the writer thread (one ``send_columns`` per body that
        moved) and start a fresh buffer."""
        rows = self._buffered
        if rows == 0:
            return
        pos, quat, times = self._pos, self._quat, self._times
        # The writer keeps these buffers and picks the rows and bodies; fresh ones here.
        self._pos, self._quat = np.empty_like(pos), np.empty_like(quat)
        self._times = np.empty_like(times)
        self._buffered = 0
        self._submit(lambda: self._send_poses(pos[:rows, self._index], quat[:rows, self._index],
                                              times[:rows]))

    def _send_poses(self, pos: np.ndarray, quat: np.ndarray, times: np.ndarray) -> None:
        rr = self._rr
        moved = self._moved(pos, quat)
        self._rows += int(moved.sum())
        for column in np.flatnonzero(moved.any(axis=0)):
            mask = moved[:, column]
            self._rec.send_columns(
                self._entities[column],
                indexes=[rr.TimeColumn(TIMELINE, duration=times[mask])],
                columns=rr.Transform3D.columns(
                    translation=pos[:, column][mask].astype(np.float32),
                    quaternion=quat[:, column][mask][:, [1, 2, 3, 0]].astype(
                        np.float32),  # wxyz -> xyzw
                ),
            )

    def checkpoint(self, wait: bool = True) -> None:
        """Have everything so far written to the file. With `wait`, return once it is there
        (a run killed after that keeps it). Without, return at once, but only once the
        previous checkpoint has reached the file: at most one is ever in flight, so a run
        killed after two checkpoints keeps everything up to the first of them, and
        usually the second too (the writer needs milliseconds for it). Rerun's own
        non-blocking flush is not enough: its file writer keeps data buffered."""
        self._await_checkpoint()
        self.flush()
        done = self._checkpointed = threading.Event()

        def job() -> None:
            try:
                self._rec.flush(timeout_sec=CHECKPOINT_TIMEOUT_S)
            finally:
                done.set()

        self._submit(job)
        if wait:
            self._await_checkpoint()

    def _await_checkpoint(self) -> None:
        if not self._checkpointed.wait(CHECKPOINT_TIMEOUT_S):
            raise RuntimeError(f"the recording did not reach {self.path} in "
                               f"{CHECKPOINT_TIMEOUT_S:g} s")
        if self._job_error is not None:
            raise RuntimeError(f"the recording writer failed: {self._job_error}") from (
                self._job_error)

    # -- episode events --------------------------------------------------------------------
    def set_time(self, seconds: float) -> None:
        """The time later events are logged at (defaults to the last pose sample's)."""
        self._time = float(seconds)

    def _log(self, entity: str, make: Callable[[], Any]) -> None:
        """Log `make()` on `entity` at the current time, on the writer thread (building Rerun
        archetypes costs milliseconds of Python that the physics need not wait for)."""
        at = self._time

        def job() -> None:
            self._rec.set_time(TIMELINE, duration=at)  # time is per thread in Rerun
            self._rec.log(entity, make())

        self._submit(job)

    def log_event(self, text: str, level: str = "INFO") -> None:
        """One line in the actions-and-events log, at the current time."""
        self._log(LOG, lambda: self._rr.TextLog(text, level=level))

    def log_beliefs(
        self, r1: Mapping[str, float] | None, r3: Mapping[str, float] | None
    ) -> None:
        """The R1 and R3 posteriors over the goals at the current time (held until the next)."""
        for level, belief in (("r1", r1), ("r3", r3)):
            for goal, p in (belief or {}).items():
                self._beliefs[f"{BELIEF}/{level}/{goal}"] = float(p)
        self.hold_beliefs()

    def hold_beliefs(self) -> None:
        """(Re)log the last beliefs at the current time, so the plot runs to the end."""
        for entity, p in self._beliefs.items():
            self._log(entity, partial(self._rr.Scalars, p))

    def log_symbolic(
        self,
        owners: Mapping[tuple[int, int, int], str],
        goals: Sequence[tuple[str, tuple[tuple[int, int, int], ...]]] = (),
    ) -> list[GoalOutline]:
        """The canonical structure, cells coloured by owner, once per goal panel, with the
        goal's outline aligned to it. Returns the outlines drawn."""
        rr = self._rr
        cells = sorted(owners)
        outlines = []
        panels = goals or [("", ())]
        x0 = 0
        centers, colors, labels_at, labels = [], [], [], []
        outline_centers, outline_colors = [], []
        for name, form in panels:
            placed, overlap = align_goal(cells, form) if form else ((), 0)
            if name:
                outlines.append(GoalOutline(name, placed, overlap, name == self._true_goal))
            both = [*cells, *placed]
            mx = min((c[0] for c in both), default=0)
            my = min((c[1] for c in both), default=0)
            width = max((c[0] for c in both), default=0) - mx + 1
            for c in cells:
                centers.append([x0 + c[0] - mx + 0.5, c[1] - my + 0.5, c[2] + 0.5])
                colors.append(OWNER_COLORS.get(owners[c], OWNER_COLORS["unknown"]))
            goal_color = TRUE_GOAL_COLOR if name == self._true_goal else OTHER_GOAL_COLOR
            for c in placed:
                outline_centers.append([x0 + c[0] - mx + 0.5, c[1] - my + 0.5, c[2] + 0.5])
                outline_colors.append(goal_color)
            if name:
                mark = " (true goal)" if name == self._true_goal else ""
                labels_at.append([x0 + width / 2, -0.8, 0.0])
                labels.append(f"{name}{mark}: {overlap}/{len(form)}")
            x0 += max(width, 3) + GOAL_PANEL_GAP
        self._log(f"{SYMBOLIC}/cells", lambda: rr.Boxes3D(
            centers=centers, half_sizes=[[0.46] * 3] * len(centers), colors=colors,
            fill_mode="solid"))
        self._log(f"{SYMBOLIC}/goals", lambda: rr.Boxes3D(
            centers=outline_centers, half_sizes=[[0.5] * 3] * len(outline_centers),
            colors=outline_colors, fill_mode="majorwireframe", radii=[0.03]))
        self._log(f"{SYMBOLIC}/labels", lambda: rr.Points3D(
            labels_at, labels=labels, radii=[0.05], show_labels=True,
            colors=[(230, 230, 230)] * len(labels_at)))
        return outlines

    def log_status(self, markdown: str) -> None:
        """The text panel: the symbolic state and the last decision (markdown)."""
        self._log(STATUS, lambda: self._rr.TextDocument(markdown, media_type="text/markdown"))

    def log_image(self, rgb: np.ndarray, jpeg_quality: int = CAMERA_JPEG_QUALITY) -> None:
        """A camera image at the current time, JPEG-compressed (on the writer thread)."""
        pixels = np.array(rgb, dtype=np.uint8, order="C")  # a copy: the caller keeps its own
        self._log(f"{CAMERA}/image",
                  lambda: self._rr.Image(pixels).compress(jpeg_quality=jpeg_quality))

    def close(self) -> None:
        """Flush and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self.flush()
        finally:
            self._jobs.put(None)
            self._worker.join()
            if self._rec is not None:
                self._rec.flush()
                self._rec.disconnect()
        if self._job_error is not None:
            raise RuntimeError(f"the recording writer failed: {self._job_error}") from (
                self._job_error)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is not None:
            try:
                self.log_event(f"episode stopped: {exc_type.__name__}: {exc}", level="ERROR")
            except Exception:
                pass
        self.close()


