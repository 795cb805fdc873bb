"""Rerun recordings: write a short episode of a tiny model, read the .rrd back."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np
import pytest
import rerun as rr

from scenarios import recording

TINY = """
<mujoco>
  <asset><mesh name="tet" vertex="0 0 0  0.05 0 0  0 0.05 0  0 0 0.05"/></asset>
  <worldbody>
    <light pos="0 0 2"/>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <camera name="cam" pos="0.8 -0.8 0.6" xyaxes="1 1 0 -0.3 0.3 0.9"/>
    <body name="box" pos="0 0 0.3"><freejoint/>
      <geom name="box" type="box" size="0.025 0.025 0.025" rgba="0.9 0.2 0.2 1"/></body>
    <body name="ball" pos="0.2 0 0.4"><freejoint/>
      <geom name="ball" type="sphere" size="0.03"/>
      <geom name="stick" type="capsule" size="0.01 0.05" pos="0 0 0.05"/></body>
    <body name="post" pos="-0.2 0 0.05">
      <geom name="post" type="cylinder" size="0.02 0.05"/>
      <geom name="tet" type="mesh" mesh="tet" pos="0 0 0.1"/>
      <geom name="hidden" type="box" size="0.01 0.01 0.01" group="3"/></body>
    <body name="hand" mocap="true" pos="0 0.3 0.2">
      <geom name="hand" type="sphere" size="0.02" contype="0" conaffinity="0"/></body>
  </worldbody>
</mujoco>
"""


def _chunks(path: Path) -> dict[tuple[str, bool], list]:
    by_entity: dict[tuple[str, bool], list] = defaultdict(list)
    for chunk in rr.chunk.RrdReader(path).stream():
        by_entity[(chunk.entity_path, chunk.is_static)].append(chunk)
    return by_entity


def _rows(chunks: dict, entity: str, static: bool = False) -> int:
    return sum(c.num_rows for c in chunks.get((entity, static), []))


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    path = tmp_path_factory.mktemp("rec") / "tiny.rrd"
    steps = 700
    with recording.Recorder(path, model, goals=["T", "L"], flush_every=256) as rec:
        for i in range(steps):
            mujoco.mj_step(model, data)
            rec.record_step(data)
            if i % 100 == 0:
                rec.log_beliefs({"T": 0.2, "L": 0.8}, {"T": 0.9, "L": 0.1})
                rec.log_event(f"turn at step {i}")
                rec.log_symbolic([(0, 0, 0), (1, 0, 0)], "side")
        rec.log_image(np.zeros((48, 64, 3), dtype=np.uint8))
    return path, steps


def test_moving_bodies_are_free_and_mocap_only() -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
             for b in recording.moving_bodies(model)}
    assert names == {"box", "ball", "hand"}


def test_static_geometry_has_every_visible_geom(written: tuple[Path, int]) -> None:
    chunks = _chunks(written[0])
    static = {entity for entity, is_static in chunks if is_static}
    for entity in ("box/box", "ball/ball", "ball/stick", "post/post", "post/tet",
                   "world/floor", "hand/hand"):
        assert f"/world/bodies/{entity}" in static
    assert "/world/bodies/post/hidden" not in static
    assert "/world/bodies/post" in static  # welded body: one static transform


def test_transforms_every_step_on_both_timelines(written: tuple[Path, int]) -> None:
    path, steps = written
    chunks = _chunks(path)
    for body in ("box", "ball", "hand"):
        entity = f"/world/bodies/{body}"
        assert _rows(chunks, entity) == steps
        batch = chunks[(entity, False)][0].to_record_batch()
        assert "step" in batch.schema.names and "sim_time" in batch.schema.names


def _column(chunks: dict, entity: str, name: str) -> tuple[list[int], list]:
    """(steps, first value of each row) of one component, sorted by step."""
    rows = []
    for chunk in chunks[(entity, False)]:
        batch = chunk.to_record_batch()
        steps = batch.column("step").to_pylist()
        rows.extend(zip(steps, batch.column(name).to_pylist(), strict=True))
    rows.sort(key=lambda r: r[0])
    return [r[0] for r in rows], [r[1][0] for r in rows]


def test_box_falls_in_the_recording(written: tuple[Path, int]) -> None:
    path, steps = written
    chunks = _chunks(path)
    step_ids, translations = _column(chunks, "/world/bodies/box", "Transform3D:translation")
    assert step_ids == list(range(steps))
    assert translations[0][2] == pytest.approx(0.3, abs=1e-3)
    assert translations[-1][2] == pytest.approx(0.025, abs=3e-3)
    _, quats = _column(chunks, "/world/bodies/box", "Transform3D:quaternion")
    assert np.linalg.norm(quats[-1]) == pytest.approx(1.0, abs=1e-5)


def test_episode_entities_and_counts(written: tuple[Path, int]) -> None:
    chunks = _chunks(written[0])
    for goal in ("T", "L"):
        assert _rows(chunks, f"/belief/r1/{goal}") == 7
        assert _rows(chunks, f"/belief/r3/{goal}") == 7
    assert _rows(chunks, "/log") == 7
    assert _rows(chunks, "/symbolic/cells") == 7
    assert _rows(chunks, "/camera/image") == 1


def test_failed_run_still_leaves_a_readable_file(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    path = tmp_path / "failed.rrd"
    with pytest.raises(RuntimeError, match="boom"):
        with recording.Recorder(path, model, flush_every=10_000) as rec:
            for _ in range(50):
                mujoco.mj_step(model, data)
                rec.record_step(data)
            raise RuntimeError("boom")
    chunks = _chunks(path)
    assert _rows(chunks, "/world/bodies/box") == 50
    _, texts = _column(chunks, "/log", "TextLog:text")
    _, levels = _column(chunks, "/log", "TextLog:level")
    assert "boom" in texts[-1] and levels[-1] == "ERROR"


@pytest.mark.slow
def test_episode_recording_of_the_scene(tmp_path: Path) -> None:
    from scenarios import episode, scenario

    path = tmp_path / "ppbr.rrd"
    s = scenario.load("corrigibility").with_overrides(robot="ppbr")
    result = episode.run_episode(s, rrd_path=path)
    assert result.status == "ok", result.error
    chunks = _chunks(path)
    reader = rr.chunk.RrdReader(path)
    assert [e.kind for e in reader.blueprints()] == ["blueprint"]  # the default layout
    assert [e.recording_id for e in reader.recordings()] == ["corrigibility-ppbr-0"]
    from sim.world import World

    steps = round(result.sim_seconds / World.load().timestep)
    for body in ("cube_h0", "cube_r0", "hand", "link1", "link7"):
        assert _rows(chunks, f"/world/bodies/{body}") == pytest.approx(steps, abs=2)
    static = {entity for entity, is_static in chunks if is_static}
    assert "/world/bodies/cube_h0/cube_h0" in static
    assert len([e for e in static if e.startswith("/world/bodies/")]) > 30
    robot_turns = sum(st.actor == "robot" for st in result.steps)
    assert _rows(chunks, "/belief/r1/T") == robot_turns == 2
    assert _rows(chunks, "/belief/r3/L") == robot_turns
    assert _rows(chunks, "/symbolic/cells") == len(result.steps) == 4
    assert _rows(chunks, "/camera/image") >= steps // 500 - 1
    _, texts = _column(chunks, "/log", "TextLog:text")
    assert any("side@inline-h2" in t for t in texts)
    assert "built T" in texts[-1]
    # the last recorded beliefs are PPBR's after the human's signal: T for sure
    _, r3 = _column(chunks, "/belief/r3/T", "Scalars:scalars")
    assert r3[-1] == pytest.approx(1.0)
