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
to the file, so a killed run leaves a file holding every completed turn.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

WORLD = "world"
BODIES = f"{WORLD}/bodies"
SYMBOLIC = "symbolic"
BELIEF = "belief"
LOG = "log"
CAMERA = "camera"
STATUS = "status"
TIMELINE = "sim_time"

POSE_TOL_M = 1e-4
"""Grid of positions: a body's pose is rewritten when it changes cell (0.1 mm: invisible)."""
QUAT_TOL = 5e-5
"""... and of quaternion components (about 0.01°)."""

OWNER_COLORS: dict[str, tuple[int, int, int]] = {
    "human": (235, 125, 35),
    "robot": (45, 115, 225),
    "unknown": (150, 150, 150),
}
"""Symbolic cells by who placed them (the scene's own supply colours, orange and blue)."""
TRUE_GOAL_COLOR = (60, 200, 90)
OTHER_GOAL_COLOR = (200, 200, 200)
GOAL_PANEL_GAP = 2
"""Empty cells between two goals' panels in the symbolic view."""
BELIEF_PALETTE: dict[str, tuple[tuple[int, int, int], ...]] = {
    "r3": ((25, 85, 200), (120, 185, 255), (0, 160, 170), (150, 120, 255)),
    "r1": ((205, 75, 0), (255, 185, 60), (190, 30, 90), (140, 100, 40)),
}
"""One colour per goal and level: R3 blues, R1 oranges (goals beyond four cycle)."""
BELIEF_MARKERS = {"r3": "Circle", "r1": "Square"}
BELIEF_AXIS = (-0.05, 1.05)
"""The plot's y range: [0, 1] with a margin, so that curves at 0 and 1 stay off the frame."""
CHECKPOINT_TIMEOUT_S = 30.0
"""Longest wait for a checkpoint to reach the file (a stuck disk fails the run loudly)."""
BACKGROUND = (40, 44, 52)
"""The 3D views' background: dark, so that a light floor or table stands out."""
FLOOR_HALF_M = 1.2
"""Half extent drawn for an infinite plane (m)."""

# mjtGeom values (stable across MuJoCo 3.x/4.x).
_PLANE, _HFIELD, _SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX, _MESH = range(8)


@dataclass(frozen=True)
class GeomShape:
    """One visible geom: its entity, body, local pose and a Rerun archetype to draw it."""

    entity: str
    body: int
    pos: tuple[float, float, float]
    quat_xyzw: tuple[float, float, float, float]
    archetype: Any


def _name(model: Any, kind: str, index: int) -> str:
    import mujoco

    obj = {"body": mujoco.mjtObj.mjOBJ_BODY, "geom": mujoco.mjtObj.mjOBJ_GEOM}[kind]
    name = mujoco.mj_id2name(model, obj, index)
    return _safe(name) if name else f"{kind}{index}"


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "_-" else "_" for c in name)


def _xyzw(quat_wxyz: Sequence[float] | np.ndarray) -> tuple[float, float, float, float]:
    w, x, y, z = (float(q) for q in quat_wxyz)
    return (x, y, z, w)


def _texture_mean(model: Any, mat: int) -> np.ndarray | None:
    """Mean RGB (0..1) of a material's texture, or None if it has none."""
    texid = np.asarray(model.mat_texid[mat]).reshape(-1)
    textures = [int(t) for t in texid if int(t) >= 0]
    if not textures:
        return None
    tex = textures[0]
    adr, channels = int(model.tex_adr[tex]), int(model.tex_nchannel[tex])
    size = int(model.tex_width[tex]) * int(model.tex_height[tex]) * channels
    pixels = np.asarray(model.tex_data[adr : adr + size], dtype=float).reshape(-1, channels)
    return pixels[:, :3].mean(axis=0) / 255.0 if channels >= 3 else None


def _rgba(model: Any, geom: int) -> np.ndarray:
    """A geom's colour; a textured material counts with its texture's mean colour."""
    mat = int(model.geom_matid[geom])
    rgba = np.array(model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[geom], dtype=float)
    if mat >= 0:
        mean = _texture_mean(model, mat)
        if mean is not None:
            rgba[:3] *= mean
    return np.clip(rgba * 255.0, 0, 255).astype(np.uint8)


def _mesh(vertices: np.ndarray, faces: np.ndarray, color: np.ndarray) -> Any:
    import rerun as rr
    import trimesh

    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    return rr.Mesh3D(
        vertex_positions=np.asarray(mesh.vertices, dtype=np.float32),
        triangle_indices=np.asarray(mesh.faces, dtype=np.uint32),
        vertex_normals=np.asarray(mesh.vertex_normals, dtype=np.float32),
        albedo_factor=color,
    )


def _archetype(model: Any, geom: int) -> Any | None:
    """A Rerun archetype for a geom in its own frame, or None for unsupported types."""
    import rerun as rr
    import trimesh

    kind = int(model.geom_type[geom])
    size = np.asarray(model.geom_size[geom], dtype=float)
    color = _rgba(model, geom)
    if kind == _BOX:
        return rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode="solid")
    if kind == _SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode="solid")
    if kind == _ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=[color], fill_mode="solid")
    if kind == _CAPSULE:
        return rr.Capsules3D(
            lengths=[2 * size[1]],
            radii=[size[0]],
            translations=[[0.0, 0.0, -size[1]]],
            colors=[color],
            fill_mode="solid",
        )
    if kind == _CYLINDER:
        cyl = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
        return _mesh(cyl.vertices, cyl.faces, color)
    if kind == _PLANE:
        half = [size[0] or FLOOR_HALF_M, size[1] or FLOOR_HALF_M, 0.0005]
        return rr.Boxes3D(
            half_sizes=[half], centers=[[0, 0, -0.0005]], colors=[color], fill_mode="solid"
        )
    if kind == _MESH:
        mesh_id = int(model.geom_dataid[geom])
        v0, nv = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
        f0, nf = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
        return _mesh(model.mesh_vert[v0 : v0 + nv], model.mesh_face[f0 : f0 + nf], color)
    return None


def scene_shapes(model: Any, max_group: int = 2) -> list[GeomShape]:
    """The geoms a default MuJoCo viewer shows (groups 0..max_group, not transparent)."""
    shapes = []
    for geom in range(model.ngeom):
        if int(model.geom_group[geom]) > max_group or _rgba(model, geom)[3] == 0:
            continue
        archetype = _archetype(model, geom)
        if archetype is None:
            continue
        body = int(model.geom_bodyid[geom])
        pos = model.geom_pos[geom]
        shapes.append(
            GeomShape(
                entity=f"{BODIES}/{_name(model, 'body', body)}/{_name(model, 'geom', geom)}",
                body=body,
                pos=(float(pos[0]), float(pos[1]), float(pos[2])),
                quat_xyzw=_xyzw(model.geom_quat[geom]),
                archetype=archetype,
            )
        )
    return shapes


def moving_bodies(model: Any) -> list[int]:
    """Bodies whose pose can change: not welded to the world, mocap, or below a mocap body."""
    moving = []
    for b in range(1, model.nbody):
        chain = b
        while chain > 0 and int(model.body_mocapid[chain]) < 0:
            chain = int(model.body_parentid[chain])
        if int(model.body_weldid[b]) != 0 or chain > 0:
            moving.append(b)
    return moving


def belief_color(level: str, index: int) -> tuple[int, int, int]:
    """The plot colour of goal number `index` for a level ("r1" or "r3")."""
    palette = BELIEF_PALETTE[level]
    return palette[index % len(palette)]


def default_blueprint(
    goals: Sequence[str] = (),
    scene_eye: tuple[Sequence[float], Sequence[float]] | None = None,
    camera: bool = True,
) -> Any:
    """The scene and the beliefs on the left; the symbolic structure, the state and decision,
    the camera (if `camera`) and the log on the right; `sim_time` selected, the whole episode
    in the plot."""
    import rerun.blueprint as rrb

    whole = rrb.VisibleTimeRange(
        TIMELINE, start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite()
    )
    eye = None
    if scene_eye is not None:
        eye = rrb.EyeControls3D(position=scene_eye[0], look_target=scene_eye[1], eye_up=(0, 0, 1))
    n = max(1, len(goals))
    span = n * 3 + (n - 1) * GOAL_PANEL_GAP  # goal panels are about 3 cells wide
    symbolic_eye = rrb.EyeControls3D(
        position=(span / 2, -0.6 * span - 4.0, 0.35 * span + 3.5),
        look_target=(span / 2, 0.5, 1.2),
        eye_up=(0, 0, 1),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin=f"/{WORLD}", name="scene", background=BACKGROUND,
                                  eye_controls=eye),
                rrb.TimeSeriesView(
                    origin=f"/{BELIEF}",
                    name="beliefs over goals (R1: squares, R3: circles)",
                    axis_y=rrb.ScalarAxis(range=BELIEF_AXIS, zoom_lock=True),
                    time_ranges=[whole],
                    plot_legend=rrb.PlotLegend(corner="LeftTop", visible=True),
                ),
                row_shares=[3, 2],
            ),
            rrb.Vertical(
                rrb.Spatial3DView(origin=f"/{SYMBOLIC}", name="symbolic structure and goals",
                                  background=BACKGROUND, eye_controls=symbolic_eye,
                                  line_grid=rrb.LineGrid3D(visible=False)),
                rrb.TextDocumentView(origin=f"/{STATUS}", name="state and last decision"),
                rrb.Horizontal(
                    rrb.Spatial2DView(origin=f"/{CAMERA}", name="camera"),
                    rrb.TextLogView(origin=f"/{LOG}", name="actions and events"),
                    column_shares=[1, 2],
                ) if camera else rrb.TextLogView(origin=f"/{LOG}", name="actions and events"),
                row_shares=[3, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=TIMELINE, state="expanded", play_state="following"),
        collapse_panels=True,
    )


@dataclass(frozen=True)
class GoalOutline:
    """One goal's cells placed over the structure where they overlap it most."""

    name: str
    cells: tuple[tuple[int, int, int], ...]
    overlap: int
    true: bool


def align_goal(
    structure: Iterable[tuple[int, int, int]], goal: Iterable[tuple[int, int, int]]
) -> tuple[tuple[tuple[int, int, int], ...], int]:
    """The goal's cells turned and shifted (lattice SE(2)) to overlap the structure most, and
    the overlap (ties: the first rotation, the smallest shift)."""
    from ppbr.blocks.group import rotate

    cells = list(structure)
    shape = list(goal)
    if not cells:
        return tuple(sorted(shape)), 0
    best: tuple[int, tuple[int, int, int], tuple[tuple[int, int, int], ...]] | None = None
    for turns in range(4):
        image = [rotate(q, turns) for q in shape]
        shifts: dict[tuple[int, int], int] = {}
        for sx, sy, sz in cells:
            for qx, qy, qz in image:
                if sz == qz:
                    key = (sx - qx, sy - qy)
                    shifts[key] = shifts.get(key, 0) + 1
        for (dx, dy), count in sorted(shifts.items()):
            placed = tuple(sorted((x + dx, y + dy, z) for x, y, z in image))
            if best is None or count > best[0]:
                best = (count, (turns, dx, dy), placed)
    assert best is not None
    return best[2], best[0]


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
        flush_every: int = 512,
        scene_eye: tuple[Sequence[float], Sequence[float]] | None = None,
        camera: bool = True,
    ) -> None:
        """`flush_every`: pose samples buffered before they are sent to the file; `camera`:
        the layout has a camera view (for `log_image`)."""
        import rerun as rr

        if flush_every < 1:
            raise ValueError(f"flush_every must be at least 1, got {flush_every}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._rr = rr
        self._model = model
        self._goals = tuple(goals)
        self._true_goal = true_goal
        self._flush_every = flush_every
        self._rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self._rec.save(str(self.path),
                       default_blueprint=default_blueprint(self._goals, scene_eye, camera))
        self._bodies = moving_bodies(model)
        n = len(self._bodies)
        self._index = np.asarray(self._bodies, dtype=np.intp)
        self._entities = [f"{BODIES}/{_name(model, 'body', b)}" for b in self._bodies]
        self._times = np.empty(flush_every, dtype=np.float64)
        self._pos = np.empty((flush_every, model.nbody, 3), dtype=np.float64)
        self._quat = np.empty((flush_every, model.nbody, 4), dtype=np.float64)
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

    def _submit(self, job: Callable[[], None]) -> None:
        """Run `job` on the writer thread, after the jobs before it. The heavy logging (static
        geometry, pose batches) runs there, mostly while the physics holds no GIL."""
        if self._job_error is not None:
            raise RuntimeError(f"the recording writer failed: {self._job_error}") from (
                self._job_error)
        self._jobs.put(job)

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
            pos, quat = _static_world_pose(self._model, body)  # model poses composed upwards
            rec.log(
                f"{BODIES}/{_name(self._model, 'body', body)}",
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
        self._pos[row] = data.xpos  # every body: a plain copy is cheaper than picking some
        self._quat[row] = data.xquat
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
        pos, quat = self._pos[:rows, self._index], self._quat[:rows, self._index]
        times = self._times[:rows]
        self._times = np.empty_like(self._times)  # the writer keeps the old one
        self._buffered = 0
        self._submit(lambda: self._send_poses(pos, quat, times))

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
        """Have everything so far written to the file; with `wait`, return once it is there
        (a run killed after that keeps it). Rerun's own non-blocking flush is not enough: its
        file writer keeps data buffered."""
        self.flush()
        done = threading.Event()

        def job() -> None:
            try:
                self._rec.flush(timeout_sec=CHECKPOINT_TIMEOUT_S)
            finally:
                done.set()

        self._submit(job)
        if wait and not done.wait(CHECKPOINT_TIMEOUT_S):
            raise RuntimeError(f"the recording did not reach {self.path} in "
                               f"{CHECKPOINT_TIMEOUT_S:g} s")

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

    def log_image(self, rgb: np.ndarray, jpeg_quality: int = 80) -> None:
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


def _static_world_pose(model: Any, body: int) -> tuple[np.ndarray, tuple[float, ...]]:
    """World translation and quaternion (x, y, z, w) of a body welded to the world."""
    import mujoco

    pos, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    chain = []
    while body > 0:
        chain.append(body)
        body = int(model.body_parentid[body])
    for b in reversed(chain):
        offset = np.zeros(3)
        mujoco.mju_rotVecQuat(offset, np.asarray(model.body_pos[b], dtype=float), quat)
        pos = pos + offset
        composed = np.zeros(4)
        mujoco.mju_mulQuat(composed, quat, np.asarray(model.body_quat[b], dtype=float))
        quat = composed
    return pos, _xyzw(quat)
