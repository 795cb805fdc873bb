"""Rerun recordings of a MuJoCo episode, generic over any model.

Static scene geometry comes from the model's geoms (boxes, spheres, capsules, ellipsoids,
planes; cylinders and meshes as triangle meshes). Body poses are buffered every physics step
and sent in batches with ``send_columns`` on the ``step`` and ``sim_time`` timelines. The
episode adds the symbolic state, the R1/R3 beliefs over the goals, a text log of actions and
events, and camera images. The file stays readable if the run stops part-way: every flush
writes what is buffered and ``close`` always runs from the context manager.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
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


def _xyzw(quat_wxyz: Sequence[float]) -> tuple[float, float, float, float]:
    w, x, y, z = (float(q) for q in quat_wxyz)
    return (x, y, z, w)


def _rgba(model: Any, geom: int) -> np.ndarray:
    mat = int(model.geom_matid[geom])
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[geom]
    return np.clip(np.asarray(rgba, dtype=float) * 255.0, 0, 255).astype(np.uint8)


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
        )
    if kind == _CYLINDER:
        cyl = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
        return _mesh(cyl.vertices, cyl.faces, color)
    if kind == _PLANE:
        half = [size[0] or 1.0, size[1] or 1.0, 0.0005]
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
    """Bodies whose pose can change: not welded to the world, or mocap."""
    return [
        b
        for b in range(1, model.nbody)
        if int(model.body_weldid[b]) != 0 or int(model.body_mocapid[b]) >= 0
    ]


def default_blueprint(goals: Sequence[str] = ()) -> Any:
    """3D scene on the left; camera, beliefs and the event log on the right."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin=f"/{WORLD}", name="scene"),
                rrb.Spatial3DView(origin=f"/{SYMBOLIC}", name="symbolic state"),
                row_shares=[3, 1],
            ),
            rrb.Vertical(
                rrb.Spatial2DView(origin=f"/{CAMERA}", name="camera"),
                rrb.TimeSeriesView(origin=f"/{BELIEF}", name="beliefs over goals"),
                rrb.TextLogView(origin=f"/{LOG}", name="actions and events"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


class Recorder:
    """Writes one episode's .rrd: geometry once, body poses in batches, episode events."""

    def __init__(
        self,
        path: str | Path,
        model: Any,
        *,
        application_id: str = "ppbr-sim",
        recording_id: str | None = None,
        goals: Sequence[str] = (),
        flush_every: int = 2000,
    ) -> None:
        import rerun as rr

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._rr = rr
        self._model = model
        self._goals = tuple(goals)
        self._flush_every = flush_every
        self._rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self._rec.save(str(self.path), default_blueprint=default_blueprint(self._goals))
        self._bodies = moving_bodies(model)
        n = len(self._bodies)
        self._index = np.asarray(self._bodies, dtype=np.intp)
        self._steps = np.empty(flush_every, dtype=np.int64)
        self._times = np.empty(flush_every, dtype=np.float64)
        self._pos = np.empty((flush_every, n, 3), dtype=np.float64)
        self._quat = np.empty((flush_every, n, 4), dtype=np.float64)
        self._buffered = 0
        self._step = 0
        self._time = 0.0
        self._closed = False
        self._log_static_scene()

    # -- static geometry -------------------------------------------------------------------
    def _log_static_scene(self) -> None:
        rr, rec = self._rr, self._rec
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for shape in scene_shapes(self._model):
            rec.log(
                shape.entity,
                rr.Transform3D(translation=shape.pos, quaternion=shape.quat_xyzw),
                static=True,
            )
            rec.log(shape.entity, shape.archetype, static=True)
        moving = set(self._bodies)
        for body in range(1, self._model.nbody):
            if body in moving:
                continue
            rec.log(
                f"{BODIES}/{_name(self._model, 'body', body)}",
                rr.Transform3D(
                    translation=self._model.body_pos[body],
                    quaternion=_xyzw(self._model.body_quat[body]),
                ),
                static=True,
            )
        for goal in self._goals:
            for level, color in (("r1", [220, 120, 40]), ("r3", [40, 120, 220])):
                rec.log(
                    f"{BELIEF}/{level}/{goal}",
                    rr.SeriesLines(names=[f"{level.upper()} b({goal})"], colors=[color]),
                    static=True,
                )

    # -- per-step body poses --------------------------------------------------------------
    @property
    def step_count(self) -> int:
        """Physics steps recorded so far."""
        return self._step

    @property
    def body_entities(self) -> list[str]:
        """Entities that get a transform every step."""
        return [f"{BODIES}/{_name(self._model, 'body', b)}" for b in self._bodies]

    def record_step(self, data: Any) -> None:
        """Buffer the moving bodies' world poses at the current physics step."""
        row = self._buffered
        self._steps[row] = self._step
        self._times[row] = data.time
        np.take(data.xpos, self._index, axis=0, out=self._pos[row])
        np.take(data.xquat, self._index, axis=0, out=self._quat[row])
        self._buffered += 1
        self._step += 1
        self._time = float(data.time)
        if self._buffered >= self._flush_every:
            self.flush()

    def flush(self) -> None:
        """Send the buffered poses, one ``send_columns`` call per moving body."""
        rows = self._buffered
        if rows == 0:
            return
        rr = self._rr
        pos = self._pos[:rows].astype(np.float32)  # (T, B, 3)
        quat = self._quat[:rows][:, :, [1, 2, 3, 0]].astype(np.float32)  # wxyz -> xyzw
        indexes = [
            rr.TimeColumn("step", sequence=self._steps[:rows].copy()),
            rr.TimeColumn("sim_time", duration=self._times[:rows].copy()),
        ]
        for column, entity in enumerate(self.body_entities):
            self._rec.send_columns(
                entity,
                indexes=indexes,
                columns=rr.Transform3D.columns(
                    translation=pos[:, column], quaternion=quat[:, column]
                ),
            )
        self._buffered = 0

    # -- episode events --------------------------------------------------------------------
    def _now(self) -> None:
        self._rec.set_time("step", sequence=self._step)
        self._rec.set_time("sim_time", duration=self._time)

    def log_event(self, text: str, level: str = "INFO") -> None:
        """One line in the actions-and-events log, at the current step."""
        self._now()
        self._rec.log(LOG, self._rr.TextLog(text, level=level))

    def log_beliefs(
        self, r1: Mapping[str, float] | None, r3: Mapping[str, float] | None
    ) -> None:
        """The R1 and R3 posteriors over the goals at the current step."""
        self._now()
        for level, belief in (("r1", r1), ("r3", r3)):
            for goal, p in (belief or {}).items():
                self._rec.log(f"{BELIEF}/{level}/{goal}", self._rr.Scalars(float(p)))

    def log_symbolic(
        self,
        cells: Iterable[tuple[int, int, int]],
        label: str = "",
        colors: Sequence[Sequence[int]] | None = None,
    ) -> None:
        """The canonical symbolic state, as unit boxes and as text."""
        self._now()
        listed = [[int(v) for v in c] for c in cells]
        centers = [[c[0] + 0.5, c[1] + 0.5, c[2] + 0.5] for c in listed]
        kwargs: dict[str, Any] = {}
        if colors is not None:
            kwargs["colors"] = colors
        self._rec.log(
            f"{SYMBOLIC}/cells",
            self._rr.Boxes3D(
                centers=centers, half_sizes=[[0.48] * 3] * len(listed), fill_mode="solid", **kwargs
            ),
        )
        self._rec.log(f"{SYMBOLIC}/state", self._rr.TextDocument(f"{label}\n{listed}"))

    def log_image(self, rgb: np.ndarray, jpeg_quality: int = 80) -> None:
        """A camera image at the current step, JPEG-compressed."""
        self._now()
        image = self._rr.Image(np.ascontiguousarray(rgb)).compress(jpeg_quality=jpeg_quality)
        self._rec.log(f"{CAMERA}/image", image)

    def close(self) -> None:
        """Flush and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self.flush()
        finally:
            self._rec.flush()
            self._rec.disconnect()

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
