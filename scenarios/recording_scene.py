"""What a recording draws of a MuJoCo scene and its episode: entity paths, colours, the
static geometry of the model's geoms (solid), the moving bodies, the default blueprint, and
goal outlines aligned to the structure. No Rerun stream here: `scenarios.recording` writes."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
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

CAMERA_JPEG_QUALITY = 60
"""JPEG quality of the recording's camera images (320 x 240 at 2 Hz, from the video's frames).
The corrigibility episode's .rrd with --video: 2.29 MB at 80, 1.98 MB at 60, of which the
images are about half; without --video there are no images (1.16 MB)."""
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
SYMBOLIC_STYLES: dict[str, tuple[str, dict[str, Any]]] = {
    "cells": ("Boxes3D", {"fill_mode": "solid"}),
    "goals": ("Boxes3D", {"fill_mode": "majorwireframe"}),
    "labels": ("Points3D", {"show_labels": True}),
}
"""The symbolic view's styles, one value for a whole entity, logged once as static rows: the
rows at each turn carry the boxes and labels only, and the file's footer, which lists every
column of every chunk, fewer columns. (Per-box values stay in the turn's rows: a static size
drew one box at the origin when the structure was still empty.)"""
CELL_HALF = 0.46
OUTLINE_HALF, OUTLINE_RADIUS = 0.5, 0.03
LABEL_RADIUS, LABEL_COLOR = 0.05, (230, 230, 230)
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


SCENE_ARRAYS = (
    "body_parentid", "body_weldid", "body_mocapid", "body_pos", "body_quat",
    "body_jntadr", "body_jntnum", "jnt_type", "jnt_qposadr", "jnt_pos", "jnt_axis", "qpos0",
    "geom_type", "geom_size", "geom_rgba", "geom_matid", "geom_group", "geom_bodyid",
    "geom_pos", "geom_quat", "geom_dataid",
    "mat_rgba", "mat_texid", "tex_adr", "tex_width", "tex_height", "tex_nchannel", "tex_data",
    "mesh_vertadr", "mesh_vertnum", "mesh_faceadr", "mesh_facenum", "mesh_vert", "mesh_face",
)
"""The model arrays a recording reads (under MuJoCo's names): what it draws, and what the
bodies' poses follow from."""


class SceneModel:
    """What a recording draws of a MuJoCo model: its sizes, body and geom names and
    `SCENE_ARRAYS`, read as the model's own attributes. The writer is sent this instead of
    the model: pickling the model (0.85 MB, when the scene's floor had a texture) cost the
    episode 1.3 ms, and these arrays go down the pipe from the model's own memory."""

    def __init__(self, nbody: int, ngeom: int, body_names: Sequence[str],
                 geom_names: Sequence[str], arrays: dict[str, np.ndarray]) -> None:
        missing = set(SCENE_ARRAYS) - set(arrays)
        if missing:
            raise ValueError(f"a scene model needs the arrays {sorted(missing)}")
        self.nbody, self.ngeom = int(nbody), int(ngeom)
        self.body_names, self.geom_names = tuple(body_names), tuple(geom_names)
        self._arrays = dict(arrays)

    @classmethod
    def of(cls, model: Any) -> SceneModel:
        """The scene of a `mujoco.MjModel` (its arrays as views: nothing is copied)."""
        import mujoco

        def names(kind: Any, count: int) -> list[str]:
            return [mujoco.mj_id2name(model, kind, i) or "" for i in range(count)]

        return cls(model.nbody, model.ngeom, names(mujoco.mjtObj.mjOBJ_BODY, model.nbody),
                   names(mujoco.mjtObj.mjOBJ_GEOM, model.ngeom),
                   {name: getattr(model, name) for name in SCENE_ARRAYS})

    def fields(self) -> dict[str, Any]:
        """The keyword arguments that make this scene again (what a message carries)."""
        return {"nbody": self.nbody, "ngeom": self.ngeom, "body_names": self.body_names,
                "geom_names": self.geom_names, "arrays": self._arrays}

    def digest(self) -> bytes:
        """A fingerprint of everything drawn of the scene (its sizes, names and arrays)."""
        import hashlib

        h = hashlib.sha1(repr((self.nbody, self.ngeom, self.body_names, self.geom_names))
                         .encode())
        for name in SCENE_ARRAYS:
            array = np.ascontiguousarray(self._arrays[name])
            h.update(f"{name}:{array.dtype.str}:{array.shape}".encode())
            h.update(array.data)
        return h.digest()

    def name(self, kind: str, index: int) -> str:
        """The name of body or geom `index` ("" if it has none)."""
        return (self.body_names if kind == "body" else self.geom_names)[index]

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):  # unpickling looks for hooks before _arrays is set
            raise AttributeError(name)
        try:
            return self._arrays[name]
        except KeyError:
            raise AttributeError(f"a scene model has no {name!r}") from None


@dataclass(frozen=True, eq=False)
class GeomShape:
    """One visible geom: its body, its pose in the body's frame, and its primitive there.

    `kind` is "box", "ellipsoid", "capsule" or "mesh"; `size` the half sizes of a box or an
    ellipsoid, or a capsule's (radius, half length); `center` the box's centre in the geom's
    frame (a plane is a thin box just below its surface); `mesh` the (vertices, faces) of a
    mesh in the geom's frame (cylinders are meshed)."""

    geom: int
    body: int
    pos: tuple[float, float, float]
    quat_wxyz: tuple[float, float, float, float]
    kind: str
    size: tuple[float, ...]
    color: tuple[int, int, int, int]
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mesh: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True)
class BodyShapes:
    """What one body's entity draws of its geoms: an archetype per kind of primitive, each
    geom an instance posed in the body's frame (a mesh: vertices moved into it)."""

    entity: str
    body: int
    archetypes: tuple[Any, ...]


def name_of(model: Any, kind: str, index: int) -> str:
    """The entity name of body or geom `index` of a model or a `SceneModel`."""
    if isinstance(model, SceneModel):
        name = model.name(kind, index)
    else:
        import mujoco

        obj = {"body": mujoco.mjtObj.mjOBJ_BODY, "geom": mujoco.mjtObj.mjOBJ_GEOM}[kind]
        name = mujoco.mj_id2name(model, obj, index)
    return safe_name(name) if name else f"{kind}{index}"


def safe_name(name: str) -> str:
    return "".join(c if c.isalnum() or c in "_-" else "_" for c in name)


def xyzw(quat_wxyz: Sequence[float] | np.ndarray) -> tuple[float, float, float, float]:
    w, x, y, z = (float(q) for q in quat_wxyz)
    return (x, y, z, w)


def texture_mean(model: Any, mat: int, means: dict[int, np.ndarray | None] | None = None
                 ) -> np.ndarray | None:
    """Mean RGB (0..1) of a material's texture, or None if it has none. `means` keeps each
    texture's mean once computed (every geom of its material asks; a 512x512 floor texture
    took 0.37 ms a pass, 3.5 ms as the float mean this replaced)."""
    texid = np.asarray(model.mat_texid[mat]).reshape(-1)
    textures = [int(t) for t in texid if int(t) >= 0]
    if not textures:
        return None
    tex = textures[0]
    if means is not None and tex in means:
        return means[tex]
    adr, channels = int(model.tex_adr[tex]), int(model.tex_nchannel[tex])
    size = int(model.tex_width[tex]) * int(model.tex_height[tex]) * channels
    pixels = np.asarray(model.tex_data[adr : adr + size]).reshape(-1, channels)
    mean = None
    if channels >= 3:  # exact integer sums, a channel at a time
        sums = [int(pixels[:, c].sum(dtype=np.uint64)) for c in range(3)]
        mean = np.array(sums, dtype=float) / (len(pixels) * 255.0)
    if means is not None:
        means[tex] = mean
    return mean


def rgba_of(model: Any, geom: int, means: dict[int, np.ndarray | None] | None = None
            ) -> np.ndarray:
    """A geom's colour; a textured material counts with its texture's mean colour (`means`:
    as for `texture_mean`)."""
    mat = int(model.geom_matid[geom])
    rgba = np.array(model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[geom], dtype=float)
    if mat >= 0:
        mean = texture_mean(model, mat, means)
        if mean is not None:
            rgba[:3] *= mean
    return np.clip(rgba * 255.0, 0, 255).astype(np.uint8)


def _rotation(quat_wxyz: Sequence[float]) -> np.ndarray:
    """The rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(q) for q in quat_wxyz)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _primitive(model: Any, geom: int) -> tuple[str, tuple[float, ...], tuple[float, float, float],
                                               tuple[np.ndarray, np.ndarray] | None] | None:
    """(kind, size, centre, mesh) of a geom in its own frame, or None for unsupported types."""
    import trimesh

    kind = int(model.geom_type[geom])
    size = np.asarray(model.geom_size[geom], dtype=float)
    if kind == _BOX:
        return "box", tuple(size), (0.0, 0.0, 0.0), None
    if kind == _SPHERE:
        return "ellipsoid", (float(size[0]),) * 3, (0.0, 0.0, 0.0), None
    if kind == _ELLIPSOID:
        return "ellipsoid", tuple(size), (0.0, 0.0, 0.0), None
    if kind == _CAPSULE:
        return "capsule", (float(size[0]), float(size[1])), (0.0, 0.0, 0.0), None
    if kind == _CYLINDER:
        cyl = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
        return "mesh", (), (0.0, 0.0, 0.0), (np.asarray(cyl.vertices), np.asarray(cyl.faces))
    if kind == _PLANE:
        half = (float(size[0]) or FLOOR_HALF_M, float(size[1]) or FLOOR_HALF_M, 0.0005)
        return "box", half, (0.0, 0.0, -0.0005), None
    if kind == _MESH:
        mesh_id = int(model.geom_dataid[geom])
        v0, nv = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
        f0, nf = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
        return "mesh", (), (0.0, 0.0, 0.0), (np.asarray(model.mesh_vert[v0 : v0 + nv]),
                                             np.asarray(model.mesh_face[f0 : f0 + nf]))
    return None


def scene_shapes(model: Any, max_group: int = 2) -> list[GeomShape]:
    """The geoms a default MuJoCo viewer shows (groups 0..max_group, not transparent)."""
    shapes = []
    means: dict[int, np.ndarray | None] = {}
    for geom in range(model.ngeom):
        if int(model.geom_group[geom]) > max_group:
            continue
        color = rgba_of(model, geom, means)
        if color[3] == 0:
            continue
        primitive = _primitive(model, geom)
        if primitive is None:
            continue
        kind, size, center, mesh = primitive
        pos, quat = model.geom_pos[geom], model.geom_quat[geom]
        shapes.append(GeomShape(
            geom=geom,
            body=int(model.geom_bodyid[geom]),
            pos=(float(pos[0]), float(pos[1]), float(pos[2])),
            quat_wxyz=(float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])),
            kind=kind, size=size, center=center, mesh=mesh,
            color=(int(color[0]), int(color[1]), int(color[2]), int(color[3])),
        ))
    return shapes


def body_shapes(model: Any, max_group: int = 2) -> list[BodyShapes]:
    """`scene_shapes` drawn on their bodies' entities, one archetype per kind and body.

    A recording's file ends with an index that closing the file builds, and it grows with the
    entities: with a child entity per geom, the corrigibility episode's file had 72 entities
    against 37 now, was 1.13 MB against 1.07, and Rerun took 6.5-7.2 ms to close it against
    5.5-6.6 (medians of 15 replays of its messages, three sittings)."""
    by_body: dict[int, list[GeomShape]] = {}
    for shape in scene_shapes(model, max_group):
        by_body.setdefault(shape.body, []).append(shape)
    return [BodyShapes(f"{BODIES}/{name_of(model, 'body', body)}", body,
                       tuple(_archetypes(shapes)))
            for body, shapes in by_body.items()]


def _in_body(shape: GeomShape, points: Any) -> np.ndarray:
    """Points (n, 3) of a geom's own frame in its body's frame."""
    return np.asarray(points, dtype=float) @ _rotation(shape.quat_wxyz).T + np.asarray(shape.pos)


def _archetypes(shapes: Sequence[GeomShape]) -> list[Any]:
    """One Rerun archetype per kind of these geoms' primitives, in their body's frame."""
    import rerun as rr

    out: list[Any] = []
    of = {kind: [s for s in shapes if s.kind == kind]
          for kind in ("box", "ellipsoid", "capsule", "mesh")}

    def quats(group: list[GeomShape]) -> list[tuple[float, float, float, float]] | None:
        """None where every geom is unrotated in its body: Rerun's default. Each component an
        entity holds costs the file's footer ~0.5 KB and its close ~11 us, whatever its size
        (the footer indexes every entity's components): dropping the cubes' identity
        quaternions and zero centres took 30 of the scene's 175 static components."""
        quats = [xyzw(s.quat_wxyz) for s in group]
        return None if all(q == (0.0, 0.0, 0.0, 1.0) for q in quats) else quats

    def centers(group: list[GeomShape]) -> list[Any] | None:
        """None where every geom sits at its body's origin (Rerun's default)."""
        points = [_in_body(s, [s.center])[0] for s in group]
        return None if not np.any(points) else points

    def colors(group: list[GeomShape]) -> list[tuple[int, ...]]:
        return [s.color for s in group]

    if of["box"]:
        out.append(rr.Boxes3D(
            half_sizes=[s.size for s in of["box"]], centers=centers(of["box"]),
            quaternions=quats(of["box"]), colors=colors(of["box"]), fill_mode="solid"))
    if of["ellipsoid"]:
        out.append(rr.Ellipsoids3D(
            half_sizes=[s.size for s in of["ellipsoid"]], centers=centers(of["ellipsoid"]),
            quaternions=quats(of["ellipsoid"]), colors=colors(of["ellipsoid"]),
            fill_mode="solid"))
    if of["capsule"]:
        # Rerun's capsule starts at its origin and runs along +z: MuJoCo's is centred
        out.append(rr.Capsules3D(
            lengths=[2 * s.size[1] for s in of["capsule"]],
            radii=[s.size[0] for s in of["capsule"]],
            translations=[_in_body(s, [[0.0, 0.0, -s.size[1]]])[0] for s in of["capsule"]],
            quaternions=quats(of["capsule"]), colors=colors(of["capsule"]),
            fill_mode="solid"))
    if of["mesh"]:
        out.append(_merged_mesh(of["mesh"]))
    return out


def _merged_mesh(shapes: Sequence[GeomShape]) -> Any:
    """The meshes of one body as one Mesh3D in its frame (per-vertex colours where the
    meshes differ in colour)."""
    import rerun as rr
    import trimesh

    positions, normals, faces, vertex_colors = [], [], [], []
    offset = 0
    for s in shapes:
        assert s.mesh is not None
        vertices, triangles = s.mesh
        mesh = trimesh.Trimesh(vertices=vertices, faces=triangles, process=False)
        positions.append(_in_body(s, mesh.vertices))
        normals.append(np.asarray(mesh.vertex_normals) @ _rotation(s.quat_wxyz).T)
        faces.append(np.asarray(mesh.faces) + offset)
        vertex_colors.append(np.tile(s.color, (len(mesh.vertices), 1)))
        offset += len(mesh.vertices)
    one_color = len({s.color for s in shapes}) == 1
    return rr.Mesh3D(
        vertex_positions=np.concatenate(positions).astype(np.float32),
        triangle_indices=np.concatenate(faces).astype(np.uint32),
        vertex_normals=np.concatenate(normals).astype(np.float32),
        albedo_factor=shapes[0].color if one_color else None,
        vertex_colors=None if one_color else np.concatenate(vertex_colors).astype(np.uint8),
    )


def body_frame(name: str) -> str:
    """The named coordinate frame of a moving body (Rerun's `CoordinateFrame`): its geoms, on
    the body's own entity, are drawn in it, and its poses, rows on the one `BODIES` entity
    (`child_frame`), set it."""
    return name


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


def static_world_pose(model: Any, body: int) -> tuple[np.ndarray, tuple[float, ...]]:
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
    return pos, xyzw(quat)
