"""Rerun recordings: write a short episode of a tiny model, read the .rrd back."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np
import pytest
import rerun as rr

from scenarios import recording
from tests.recorded_poses import POSES_ENTITY, body_column, rows_per_body

TINY = """
<mujoco>
  <asset>
    <mesh name="tet" vertex="0 0 0  0.05 0 0  0 0.05 0  0 0 0.05"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             width="64" height="64"/>
    <material name="floor" texture="grid"/>
  </asset>
  <worldbody>
    <light pos="0 0 2"/>
    <geom name="floor" type="plane" size="1 1 0.1" material="floor"/>
    <camera name="cam" pos="0.8 -0.8 0.6" xyaxes="1 1 0 -0.3 0.3 0.9"/>
    <body name="box" pos="0 0 0.3"><freejoint/>
      <geom name="box" type="box" size="0.025 0.025 0.025" rgba="0.9 0.2 0.2 1"/></body>
    <body name="ball" pos="0.2 0 0.4"><freejoint/>
      <geom name="ball" type="sphere" size="0.03"/>
      <geom name="stick" type="capsule" size="0.01 0.05" pos="0 0 0.05"/></body>
    <body name="base" pos="-0.2 0 0.05">
      <body name="post" pos="0 0.1 0">
        <geom name="post" type="cylinder" size="0.02 0.05"/>
        <geom name="tet" type="mesh" mesh="tet" pos="0 0 0.1"/>
        <geom name="hidden" type="box" size="0.01 0.01 0.01" group="3"/></body></body>
    <body name="hand" mocap="true" pos="0 0.3 0.2">
      <geom name="hand" type="sphere" size="0.02" contype="0" conaffinity="0"/>
      <body name="finger" pos="0 0 -0.03">
        <geom name="finger" type="box" size="0.005 0.005 0.01" contype="0" conaffinity="0"/>
      </body></body>
  </worldbody>
</mujoco>
"""
SAMPLE_EVERY = 10  # physics steps per pose sample in the tiny episode (2 ms steps: 50 Hz)


def _chunks(path: Path) -> dict[tuple[str, bool], list]:
    by_entity: dict[tuple[str, bool], list] = defaultdict(list)
    for chunk in rr.chunk.RrdReader(path).stream():
        by_entity[(chunk.entity_path, chunk.is_static)].append(chunk)
    return by_entity


def _column(chunks: dict, entity: str, name: str, static: bool = False) -> tuple[list, list]:
    """(sim_time in seconds, value of each row) of one component, sorted by time."""
    rows = []
    for chunk in chunks[(entity, static)]:
        batch = chunk.to_record_batch()
        times = (batch.column(recording.TIMELINE).cast("int64").to_pylist() if not static
                 else [0] * batch.num_rows)
        rows.extend(zip([t / 1e9 for t in times], batch.column(name).to_pylist(), strict=True))
    rows.sort(key=lambda r: r[0])
    return [r[0] for r in rows], [r[1] for r in rows]


def _pose(chunks: dict, body: str, name: str) -> tuple[list, list]:
    """(sim_time in seconds, value of each row) of one pose component of `body`."""
    return body_column(chunks.get((POSES_ENTITY, False), []), body, name)


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    path = tmp_path_factory.mktemp("rec") / "tiny.rrd"
    steps = 700
    with recording.Recorder(path, model, goals=["T", "L"], true_goal="T", flush_every=16) as rec:
        rec.record_pose(data)  # t = 0
        for i in range(1, steps + 1):
            data.mocap_pos[0, 0] = 0.1 * min(i, 300) / 300  # the hand moves, then stops
            mujoco.mj_step(model, data)
            if i % SAMPLE_EVERY == 0:
                rec.record_pose(data)
            if i % 100 == 0:
                rec.log_beliefs({"T": 0.2, "L": 0.8}, {"T": 0.9, "L": 0.1})
                rec.log_event(f"turn at step {i}")
                rec.log_symbolic({(0, 0, 0): "human", (1, 0, 0): "robot"},
                                 [("T", ((0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 1, 0))),
                                  ("L", ((0, 0, 0), (0, 1, 0), (0, 2, 0), (1, 0, 0)))])
                rec.checkpoint()
        rec.hold_beliefs()
        rec.log_image(np.zeros((48, 64, 3), dtype=np.uint8))
    return path, steps


def test_moving_bodies_are_free_mocap_and_below_mocap() -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
             for b in recording.moving_bodies(model)}
    assert names == {"box", "ball", "hand", "finger"}


def test_static_geometry_is_solid_and_placed_in_the_world(written: tuple[Path, int]) -> None:
    chunks = _chunks(written[0])
    static = {entity for entity, is_static in chunks if is_static}
    # every geom is drawn on its body's own entity: no entity per geom
    for body in ("box", "ball", "post", "world", "hand", "finger"):
        assert f"/world/bodies/{body}" in static
    assert not [e for e in static if e.startswith("/world/bodies/") and e.count("/") > 3]
    # a welded body below another: its static transform is its world position
    _, translation = _column(chunks, "/world/bodies/post", "Transform3D:translation", True)
    assert translation[0][0] == pytest.approx([-0.2, 0.1, 0.05])
    # the post's cylinder and mesh are one mesh (24-sided cylinder: 50 vertices; the
    # tetrahedron: 4); its hidden box (group 3) is not drawn
    _, vertices = _column(chunks, "/world/bodies/post", "Mesh3D:vertex_positions", True)
    assert len(vertices[0]) == 50 + 4
    assert max(v[2] for v in vertices[0]) == pytest.approx(0.15)  # the tet's tip, 0.1 up
    assert ("/world/bodies/post", "Boxes3D:half_sizes") not in _static_columns(chunks)
    # the ball's sphere and stick: two archetypes on one entity, the capsule solid
    _, fill = _column(chunks, "/world/bodies/ball", "Capsules3D:fill_mode", True)
    assert fill[0] == [rr.components.FillMode.Solid.value]
    _, start = _column(chunks, "/world/bodies/ball", "Capsules3D:translations", True)
    assert start[0][0] == pytest.approx([0.0, 0.0, 0.0])  # centred 5 cm up, 10 cm long
    _, radius = _column(chunks, "/world/bodies/ball", "Ellipsoids3D:half_sizes", True)
    assert radius[0][0] == pytest.approx([0.03] * 3)
    # the textured floor takes its texture's mean colour (a dark blue), not the white material
    _, colors = _column(chunks, "/world/bodies/world", "Boxes3D:colors", True)
    rgba = colors[0][0]
    red, green, blue = (rgba >> 24) & 255, (rgba >> 16) & 255, (rgba >> 8) & 255
    assert (red, green, blue) == pytest.approx((38, 64, 89), abs=2)


def _static_columns(chunks: dict) -> set[tuple[str, str]]:
    return {(entity, name) for (entity, is_static), found in chunks.items() if is_static
            for chunk in found for name in chunk.to_record_batch().schema.names}


def test_poses_only_when_a_body_moves_on_sim_time(written: tuple[Path, int]) -> None:
    path, steps = written
    chunks = _chunks(path)
    samples = steps // SAMPLE_EVERY + 1
    batch = chunks[(POSES_ENTITY, False)][0].to_record_batch()
    assert recording.TIMELINE in batch.schema.names and "step" not in batch.schema.names
    # every moving body's poses on one entity, each row naming its body's frame, which the
    # body's own entity (its geoms) declares
    for body in ("box", "ball", "hand", "finger"):
        _, frame = _column(chunks, f"/world/bodies/{body}", "CoordinateFrame:frame", True)
        assert frame == [[body]]
    assert ("/world/bodies/box", False) not in chunks
    times, translations = _pose(chunks, "box", "Transform3D:translation")
    assert times[0] == 0.0 and translations[0][0][2] == pytest.approx(0.3, abs=1e-6)
    assert translations[-1][0][2] == pytest.approx(0.025, abs=3e-3)  # fell onto the floor
    assert len(times) < samples  # at rest: no more rows
    # the mocap hand and the body under it move for 300 steps (30 samples) and then stop
    hand_times, hand = _pose(chunks, "hand", "Transform3D:translation")
    assert hand[0][0][0] == pytest.approx(0.0) and hand[-1][0][0] == pytest.approx(0.1)
    assert 25 <= len(hand_times) <= 32 and max(hand_times) <= 0.62
    finger_times, finger = _pose(chunks, "finger", "Transform3D:translation")
    assert finger_times == hand_times and finger[-1][0] == pytest.approx([0.1, 0.3, 0.17])
    _, quats = _pose(chunks, "box", "Transform3D:quaternion")
    assert np.linalg.norm(quats[-1][0]) == pytest.approx(1.0, abs=1e-5)


def test_beliefs_are_held_to_the_end(written: tuple[Path, int]) -> None:
    chunks = _chunks(written[0])
    for level, goal, p in (("r1", "T", 0.2), ("r3", "L", 0.1)):
        times, values = _column(chunks, f"/belief/{level}/{goal}", "Scalars:scalars")
        assert len(times) == 8 and times[-1] == pytest.approx(1.4)  # 7 logs and the hold
        assert values[-1] == [pytest.approx(p)]
    _, names = _column(chunks, "/belief/r3/T", "SeriesLines:names", True)
    assert names[0] == ["R3 b(T) (true goal)"]
    _, mode = _column(chunks, "/belief/r3/T", "SeriesLines:interpolation_mode", True)
    assert mode[0] == [rr.components.InterpolationMode.StepAfter.value]
    colors = {_column(chunks, f"/belief/{lv}/{g}", "SeriesLines:colors", True)[1][0][0]
              for lv in ("r1", "r3") for g in ("T", "L")}
    assert len(colors) == 4  # R1 and R3, T and L: four colours


def test_symbolic_cells_by_owner_and_goal_outlines(written: tuple[Path, int]) -> None:
    chunks = _chunks(written[0])
    _, colors = _column(chunks, "/symbolic/cells", "Boxes3D:colors")
    human, robot = (int.from_bytes(bytes([*recording.OWNER_COLORS[o], 255]), "big")
                    for o in ("human", "robot"))
    assert colors[-1] == [human, robot, human, robot]  # one panel per goal
    _, outlines = _column(chunks, "/symbolic/goals", "Boxes3D:centers")
    assert len(outlines[-1]) == 8  # both goals' four cells
    _, labels = _column(chunks, "/symbolic/labels", "Points3D:labels")
    assert labels[-1] == ["T (true goal): 2/4", "L: 2/4"]


def test_an_empty_structure_draws_no_box(tmp_path: Path) -> None:
    """Before the first block the cells entity holds no box: its static rows are styles only
    (a static size once drew one box at the origin of the empty table), and every per-box
    component of the turn's row is as long as its centres."""
    model = mujoco.MjModel.from_xml_string(TINY)
    path = tmp_path / "empty.rrd"
    with recording.Recorder(path, model, goals=["T"], true_goal="T") as rec:
        rec.log_symbolic({}, [("T", ((0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 1, 0)))])
        rec.log_symbolic({(0, 0, 0): "human"}, [("T", ((0, 0, 0), (1, 0, 0), (2, 0, 0),
                                                       (1, 1, 0)))])
    chunks = _chunks(path)
    static = {name for c in chunks[("/symbolic/cells", True)]
              for name in c.to_record_batch().schema.names if "RowId" not in name}
    assert static == {"Boxes3D:fill_mode"}
    for name in ("Boxes3D:centers", "Boxes3D:half_sizes", "Boxes3D:colors"):
        _, rows = _column(chunks, "/symbolic/cells", name)
        assert [len(r) for r in rows] == [0, 1], name
    for entity, per_item in (("/symbolic/goals", ("centers", "half_sizes", "radii")),
                             ("/symbolic/labels", ("positions", "radii", "colors"))):
        kind = "Boxes3D" if "goals" in entity else "Points3D"
        lengths = {len(_column(chunks, entity, f"{kind}:{c}")[1][0]) for c in per_item}
        assert len(lengths) == 1, entity  # one value per box or label


def test_align_goal_turns_and_shifts_onto_the_structure() -> None:
    line = ((0, 0, 0), (1, 0, 0), (2, 0, 0))
    placed, overlap = recording.align_goal([(5, 3, 0), (5, 4, 0)], line)
    assert overlap == 2 and set(placed) >= {(5, 3, 0), (5, 4, 0)}
    assert recording.align_goal([], line) == (line, 0)


def test_blueprint_views_and_default_timeline(written: tuple[Path, int]) -> None:
    reader = rr.chunk.RrdReader(written[0])
    views, timeline, indexes = set(), None, set()
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        indexes |= {name for name in batch.schema.names if ":" not in name}
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            views.add((batch.column("ViewBlueprint:class_identifier").to_pylist()[0][0],
                       batch.column("ViewBlueprint:space_origin").to_pylist()[0][0]))
        if "TimePanelBlueprint:timeline" in batch.schema.names:
            timeline = batch.column("TimePanelBlueprint:timeline").to_pylist()[0][0]
    assert views == {("3D", "/world"), ("3D", "/symbolic"), ("TimeSeries", "/belief"),
                     ("TextDocument", "/status"), ("2D", "/camera"), ("TextLog", "/log")}
    assert timeline == "sim_time"
    assert indexes == {"blueprint", "rerun.controls.RowId"}  # no log_time: the writer's clock


def test_failed_run_still_leaves_a_readable_file(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    path = tmp_path / "failed.rrd"
    with pytest.raises(RuntimeError, match="boom"):
        with recording.Recorder(path, model, flush_every=10_000) as rec:
            for _ in range(50):
                mujoco.mj_step(model, data)
                rec.record_pose(data)
            raise RuntimeError("boom")
    chunks = _chunks(path)
    rows = rows_per_body(chunks[(POSES_ENTITY, False)])
    assert 45 <= rows["box"] <= 50  # falling: (nearly) every sample
    _, texts = _column(chunks, "/log", "TextLog:text")
    _, levels = _column(chunks, "/log", "TextLog:level")
    assert "boom" in texts[-1][0] and levels[-1] == ["ERROR"]


@pytest.mark.slow
def test_samples_in_batches_record_as_samples_one_by_one(tmp_path: Path) -> None:
    """`record_samples` (an open-loop run's states, in batches that straddle the pose
    batches) writes the same poses as `record_pose` at each of those states."""
    from types import SimpleNamespace

    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    one, many = tmp_path / "one.rrd", tmp_path / "many.rrd"
    taken: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
    with recording.Recorder(one, model, flush_every=16) as rec:
        for i in range(1, 401):
            data.mocap_pos[0, 0] = 0.1 * i / 400
            mujoco.mj_step(model, data)
            if i % SAMPLE_EVERY == 0:
                rec.record_pose(data)
                taken.append((data.time, data.qpos.copy(), data.mocap_pos.copy(),
                              data.mocap_quat.copy()))
    with recording.Recorder(many, model, flush_every=16) as rec:
        for part in (taken[:7], taken[7:30], taken[30:]):
            rec.record_samples(SimpleNamespace(
                times=np.array([t for t, *_ in part]), qpos=np.array([q for _, q, _, _ in part]),
                mocap_pos=np.array([p for *_, p, _ in part]),
                mocap_quat=np.array([q for *_, q in part])))
        assert rec.sample_count == len(taken) == 40
    a, b = _chunks(one), _chunks(many)
    for body in ("box", "ball", "hand", "finger"):
        assert _pose(a, body, "Transform3D:translation") == _pose(
            b, body, "Transform3D:translation")
        assert _pose(a, body, "Transform3D:quaternion") == _pose(
            b, body, "Transform3D:quaternion")
    _, hand = _pose(b, "hand", "Transform3D:translation")
    assert len(hand) > 30  # the hand moved all along


def test_episode_recording_of_the_scene(tmp_path: Path) -> None:
    from scenarios import episode, scenario

    path = tmp_path / "ppbr.rrd"
    s = scenario.load("corrigibility").with_overrides(robot="ppbr")
    result = episode.run_episode(s, rrd_path=path)
    assert result.status == "ok", result.error
    assert path.stat().st_size <= 2_000_000
    chunks = _chunks(path)
    reader = rr.chunk.RrdReader(path)
    assert [e.recording_id for e in reader.recordings()] == ["corrigibility-ppbr-0"]
    timelines = {name for (entity, static), cs in chunks.items() if not static
                 for c in cs for name in c.to_record_batch().schema.names
                 if name in ("step", "sim_time", "log_time", "log_tick")}
    assert timelines == {"sim_time"}  # not the SDK's log_time: the writer's wall clock
    # poses from t = 0, at most at the 60 Hz rate, and the hand's among them
    samples = result.sim_seconds * 60  # 55.6 Hz: a sample every 6 steps of 3 ms
    for body in ("cube_h0", "cube_r0", "hand", "link1", "link7"):
        times, _ = _pose(chunks, body, "Transform3D:translation")
        assert times[0] == 0.0 and 1 < len(times) <= samples + 2
    _, hand = _pose(chunks, "hand", "Transform3D:translation")
    assert len({tuple(np.round(p[0], 3)) for p in hand}) > 50  # the hand travels
    # the beliefs: the prior at t = 0, one row at each decision, held at the end
    decisions = [st for st in result.steps if st.actor == "robot"]
    times, r3 = _column(chunks, "/belief/r3/T", "Scalars:scalars")
    assert len(times) == len(decisions) + 2 and times[0] == 0.0
    assert times[-1] == pytest.approx(result.sim_seconds, abs=0.02)
    assert r3[-1] == [pytest.approx(1.0)]  # PPBR after the human's signal: T for sure
    _, texts = _column(chunks, "/log", "TextLog:text")
    assert sum(t[0].startswith("DECISION") for t in texts) == len(decisions)
    assert "built T" in texts[-1][0]
    # the symbolic structure: every cell coloured by who placed it, as the records say
    _, colors = _column(chunks, "/symbolic/cells", "Boxes3D:colors")
    owners = {int.from_bytes(bytes([*c, 255]), "big"): o
              for o, c in recording.OWNER_COLORS.items()}
    placed = [owners[c] for c in colors[-1][:len(result.final_state)]]
    assert sorted(placed) == sorted(st.actor for st in result.steps if st.decision == "place")
    times, status = _column(chunks, "/status", "TextDocument:text")
    assert len(status) == 1 + len(result.steps) + len(decisions)  # start, turns, decisions
    assert "side@inline-h2" in status[-1][0] and "Last decision" in status[-1][0]


def test_run_refuses_a_bad_record_rate(capsys: pytest.CaptureFixture) -> None:
    from scenarios.cli import main

    for bad in ("0", "-5", "5000"):
        assert main(["run", "corrigibility", "--record-hz", bad]) == 2
        assert "--record-hz" in capsys.readouterr().err


def test_recording_observer_refuses_a_bad_rate(tmp_path: Path) -> None:
    from scenarios.observers import RecordingObserver

    with pytest.raises(ValueError, match="positive"):
        RecordingObserver(tmp_path / "x.rrd", tick_hz=0.0)
