"""Rerun recordings of a MuJoCo episode, generic over any model.

Static scene geometry comes from the model's geoms (boxes, spheres, capsules, ellipsoids,
planes; cylinders and meshes as triangle meshes), drawn solid. Body poses are sampled at the
observer's rate (60 Hz by default) on the ``sim_time`` timeline; a body's pose is written only
when it moved since its last written pose by more than `POSE_TOL_M` / `QUAT_TOL`, so the
viewer (which holds the latest value) shows the same motion at a fraction of the rows.

The episode adds the symbolic structure (cells coloured by who placed them, each goal's
outline aligned to it), the R1/R3 beliefs over the goals as step plots held to the end, a text
panel with the symbolic state and the last decision, a log of actions and events, and camera
images. Every Rerun call runs in a writer process (scenarios.recording_writer): the episode's
process only copies the state the poses follow from (qpos and the mocap poses; the writer
works out the poses) and sends plain data, its logs together with the next pose batch,
checkpoint or close. Crash safety: `checkpoint` (called at each completed turn) has
everything logged written to the file, one checkpoint in flight at a time; a killed
episode's writer still closes the file with all it was sent: all but the samples the world
still held (`sim.world.HELD_SAMPLES`) and the recorder's last batch, and the logs waiting with
them, 8 s of simulated time at most.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import mujoco
import numpy as np

from scenarios.kinematics import sample_width
from scenarios.pose_arena import PoseSlot
from scenarios.recording_scene import (
    BELIEF,
    CAMERA,
    CAMERA_JPEG_QUALITY,
    CELL_HALF,
    CHECKPOINT_TIMEOUT_S,
    GOAL_PANEL_GAP,
    LABEL_COLOR,
    LABEL_RADIUS,
    LOG,
    OTHER_GOAL_COLOR,
    OUTLINE_HALF,
    OUTLINE_RADIUS,
    OWNER_COLORS,
    STATUS,
    SYMBOLIC,
    TIMELINE,
    TRUE_GOAL_COLOR,
    GoalOutline,
    SceneModel,
    align_goal,
    moving_bodies,
)
from scenarios.recording_writer import CLOSE_TIMEOUT_S, WriterError, writer

__all__ = ["TIMELINE", "GoalOutline", "Recorder", "align_goal", "moving_bodies"]

SAMPLED_STATE = int(mujoco.mjtState.mjSTATE_QPOS | mujoco.mjtState.mjSTATE_MOCAP_POS
                    | mujoco.mjtState.mjSTATE_MOCAP_QUAT)
"""What a pose sample holds (`mj_getState`'s layout): every body's pose follows from it."""


class Recorder:
    """Writes one episode's .rrd: geometry once, sampled body poses in batches, events. The
    Rerun calls run in the writer process (scenarios.recording_writer)."""

    def __init__(
        self,
        path: str | Path,
        model: Any,
        *,
        application_id: str = "ppbr-sim",
        recording_id: str | None = None,
        goals: Sequence[str] = (),
        true_goal: str | None = None,
        flush_every: int = 240,
        scene_eye: tuple[Sequence[float], Sequence[float]] | None = None,
        camera: bool = True,
    ) -> None:
        """`flush_every`: pose samples buffered before they are sent to the writer (each
        turn's checkpoint sends them too; the default, 4 s at 60 Hz, keeps the writer busy
        along the way, so that little is left for it when the episode closes the file:
        closing waited 11-12 ms with 2048, 8.6-9.8 ms with 240); `camera`: the layout has a
        camera view (for `log_image`)."""
        if flush_every < 1:
            raise ValueError(f"flush_every must be at least 1, got {flush_every}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "wb"):  # a path that cannot be written fails here, not later
            pass
        # ... and goes again, for the writer to create: ext4 starts writing back a file at
        # its close when it was opened with O_TRUNC over an existing one, even an empty one
        # (auto_da_alloc), and that close is the end of every recording
        self.path.unlink()
        self._goals = tuple(goals)
        self._true_goal = true_goal
        self._flush_every = flush_every
        self._writer = writer()
        # A sample is the state the bodies' poses follow from: qpos, then the mocap bodies'
        # positions and quaternions (mjtState's order); the writer works the poses out.
        # Samples go into memory the writer reads, where it shares some (two slots; the
        # writer reads one batch while we fill the next), else into our own buffers, whose
        # batches go down the pipe.
        self._model = model
        self._nq, self._nmocap = int(model.nq), int(model.nmocap)
        width = sample_width(self._nq, self._nmocap)
        self._own = (np.empty(flush_every), np.empty((flush_every, width)))
        self._slots = self._writer.pose_slots(flush_every, width)
        self._filling: PoseSlot | None = None  # the slot the samples go to (None: our own)
        self._times, self._rows_of = self._own
        self._fill_next()
        self._buffered = 0
        self._sent = 0  # samples sent to the writer
        self._rows = 0
        self._time = 0.0
        self._beliefs: dict[str, float] = {}
        self._closed = False
        self._checkpoints = 0  # sent so far; the writer answers each once it is on disk
        self._pending: list[tuple[Any, ...]] = []  # logs not sent yet: (time, entity, kind, ..)
        self._sid = self._writer.session()
        self._send(("open", self._sid, str(self.path), SceneModel.of(model).fields(),
                    application_id, recording_id, self._goals, true_goal, scene_eye, camera))

    def _send(self, *messages: tuple[Any, ...]) -> None:
        """Hand messages to the writer, after the logs waiting for one, in one write (raises
        WriterError, a RuntimeError, if it exited; its failures come back at the next
        checkpoint or `close`: looking for them on every message cost a syscall each). Each
        write that wakes the writer cost the episode 0.1-0.4 ms of CPU here."""
        if self._pending:
            logs, self._pending = self._pending, []
            messages = (("logs", self._sid, logs), *messages)
        self._writer.send_all(messages)

    # -- sampled body poses ---------------------------------------------------------------
    @property
    def sample_count(self) -> int:
        """Pose samples taken so far."""
        return self._sent + self._buffered

    @property
    def pose_rows(self) -> int:
        """Transform rows written (over all bodies; known once the file is closed)."""
        return self._rows

    def record_pose(self, data: Any) -> None:
        """Sample the bodies' poses at `data.time`: a copy of the state they follow from
        (the writer works out the poses, and which bodies moved, per batch)."""
        row = self._buffered
        mujoco.mj_getState(self._model, data, self._rows_of[row], SAMPLED_STATE)
        self._time = self._times[row] = data.time
        self._buffered = row = row + 1
        if row >= self._flush_every:
            self.flush()

    def record_samples(self, samples: Any) -> None:
        """Sample the bodies' poses at many times at once: `samples` holds `times` (n,),
        `qpos` (n, nq), `mocap_pos` (n, nmocap, 3), `mocap_quat` (n, nmocap, 4), as
        `sim.world.Samples` does."""
        count, done = len(samples.times), 0
        nq, pos_end = self._nq, self._nq + 3 * self._nmocap
        while done < count:
            row = self._buffered
            take = min(count - done, self._flush_every - row)
            rows, picked = self._rows_of[row : row + take], slice(done, done + take)
            rows[:, :nq] = samples.qpos[picked]
            rows[:, nq:pos_end] = samples.mocap_pos[picked].reshape(take, pos_end - nq)
            rows[:, pos_end:] = samples.mocap_quat[picked].reshape(take, 4 * self._nmocap)
            self._times[row : row + take] = samples.times[picked]
            self._buffered = row + take
            done += take
            if self._buffered >= self._flush_every:
                self.flush()
        if count:
            self._time = float(samples.times[-1])

    def flush(self) -> None:
        """Send the buffered samples to the writer (which works out the poses and sends the
        rows of the bodies that moved, one ``send_columns`` a batch)."""
        batch = self._batch()
        if batch:
            self._send(*batch)

    def _batch(self) -> tuple[tuple[Any, ...], ...]:
        """The buffered samples as a "poses" message (none if none are buffered), to be sent
        before the next sample is taken; sampling goes on into the next buffers."""
        rows = self._buffered
        if rows == 0:
            return ()
        self._buffered = 0
        self._sent += rows
        if self._filling is not None:  # the writer reads the slot where it lies
            message: tuple[Any, ...] = ("poses", self._sid, self._filling.send(rows))
        else:  # the rows go to the writer straight from these buffers
            message = ("poses", self._sid, self._rows_of[:rows], self._times[:rows])
        self._fill_next()
        return (message,)

    def _fill_next(self) -> None:
        """Sample into a slot the writer is done with, else into our own buffers (never
        wait for the writer: the first batches of a run come while it still starts)."""
        free = [s for s in self._slots or () if not s.busy and s is not self._filling]
        self._filling = free[0] if free else None
        target = self._filling
        self._times, self._rows_of = (
            (target.times, target.rows) if target is not None else self._own)

    def checkpoint(self, wait: bool = True) -> None:
        """Have everything so far written to the file. With `wait`, return once it is there
        (a run killed after that keeps it). Without, return at once, but only once the
        previous checkpoint has reached the file: at most one is ever in flight. (A killed
        run keeps more: the writer is a process of its own and closes the file with
        everything it was sent.) Rerun's own non-blocking flush is not enough: its file
        writer keeps data buffered."""
        self._await_checkpoint()
        n = self._checkpoints + 1  # the samples, the logs and the checkpoint in one write
        self._send(*self._batch(), ("flush", self._sid, n))
        self._checkpoints = n  # sent: an answer is due
        if wait:
            self._await_checkpoint()

    def _await_checkpoint(self) -> None:
        if self._checkpoints == 0:
            return
        n = self._checkpoints
        try:
            answer = self._writer.wait(
                self._sid, lambda a: a[0] == "flushed" and a[2] >= n, CHECKPOINT_TIMEOUT_S)
        except WriterError as exc:
            raise RuntimeError(f"the recording did not reach {self.path}: {exc}") from exc
        if answer[0] == "failed":
            raise RuntimeError(f"the recording writer failed: {answer[2]}")

    # -- episode events --------------------------------------------------------------------
    def set_time(self, seconds: float) -> None:
        """The time later events are logged at (defaults to the last pose sample's)."""
        self._time = float(seconds)

    def _log(self, entity: str, kind: str, **payload: Any) -> None:
        """Log the archetype `kind` (a Rerun class name, or "image") built from `payload` on
        `entity` at the current time; the writer builds it. The logs wait for the next pose
        batch, checkpoint or close and go with it: each write to the writer cost the episode
        more than its bytes (a write that wakes the writer's CPU, ~0.1 ms here)."""
        self._pending.append((self._time, entity, kind, payload))

    def log_event(self, text: str, level: str = "INFO") -> None:
        """One line in the actions-and-events log, at the current time."""
        self._log(LOG, "TextLog", text=text, level=level)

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
            self._log(entity, "Scalars", scalars=p)

    def log_symbolic(
        self,
        owners: Mapping[tuple[int, int, int], str],
        goals: Sequence[tuple[str, tuple[tuple[int, int, int], ...]]] = (),
    ) -> list[GoalOutline]:
        """The canonical structure, cells coloured by owner, once per goal panel, with the
        goal's outline aligned to it. Returns the outlines drawn."""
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
        # the fill modes and label switch are the entities' static rows (`SYMBOLIC_STYLES`)
        self._log(f"{SYMBOLIC}/cells", "Boxes3D", centers=centers,
                  half_sizes=[[CELL_HALF] * 3] * len(centers), colors=colors)
        n = len(outline_centers)
        self._log(f"{SYMBOLIC}/goals", "Boxes3D", centers=outline_centers,
                  half_sizes=[[OUTLINE_HALF] * 3] * n, colors=outline_colors,
                  radii=[OUTLINE_RADIUS] * n)
        self._log(f"{SYMBOLIC}/labels", "Points3D", positions=labels_at, labels=labels,
                  radii=[LABEL_RADIUS] * len(labels), colors=[LABEL_COLOR] * len(labels))
        return outlines

    def log_status(self, markdown: str) -> None:
        """The text panel: the symbolic state and the last decision (markdown)."""
        self._log(STATUS, "TextDocument", text=markdown)  # markdown: its static row

    def log_image(self, rgb: np.ndarray, jpeg_quality: int = CAMERA_JPEG_QUALITY) -> None:
        """A camera image at the current time, JPEG-compressed (by the writer)."""
        pixels = np.ascontiguousarray(rgb, dtype=np.uint8)  # sent as bytes: no copy kept
        self._log(f"{CAMERA}/image", "image", pixels=pixels, quality=jpeg_quality)
        logs, self._pending = self._pending, []  # now: the frame's buffer is reused
        self._writer.send(("logs", self._sid, logs))

    def close(self) -> None:
        """Flush and close the file, once the writer has it all (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:  # the last samples, the logs and the close in one write
            self._send(*self._batch(), ("close", self._sid))
            answer = self._writer.wait(self._sid, lambda a: a[0] == "closed", CLOSE_TIMEOUT_S)
        except WriterError as exc:
            raise RuntimeError(f"the recording of {self.path} failed: {exc}") from exc
        finally:
            self._writer.forget(self._sid)
            if self._slots is not None:  # read by now, or the writer is gone
                self._writer.give_slots(self._slots)
        error = answer[3] if answer[0] == "closed" else answer[2]
        if answer[0] == "closed":
            self._rows = int(answer[2])
        if error is not None:
            raise RuntimeError(f"the recording writer failed: {error}")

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


