"""The writer process: Rerun's calls run outside the episode's process, failures come back to
the recorder, a killed parent's file is still closed, and the thread fallback writes the same
file."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from collections import Counter
from pathlib import Path

import mujoco
import numpy as np
import pytest
import rerun as rr

from scenarios import recording, recording_writer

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
    rows: Counter[str] = Counter()
    for chunk in rr.chunk.RrdReader(path).stream():
        rows[chunk.entity_path] += chunk.num_rows
    return rows


def test_the_writer_is_a_process_of_its_own(tmp_path: Path) -> None:
    _record(tmp_path / "a.rrd")
    writer = recording_writer.writer()
    assert isinstance(writer, recording_writer.ProcessWriter)
    assert writer._process.pid != os.getpid() and writer.alive
    assert _rows(tmp_path / "a.rrd")["/world/bodies/box"] > 50  # the falling box


def test_the_thread_writer_writes_the_same_file(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    _record(tmp_path / "process.rrd")
    thread = recording_writer.ThreadWriter()
    monkeypatch.setattr(recording, "writer", lambda: thread)
    _record(tmp_path / "thread.rrd")
    thread.stop()
    assert _rows(tmp_path / "thread.rrd") == _rows(tmp_path / "process.rrd")


def test_a_failure_in_the_writer_reaches_the_recorder(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    rec = recording.Recorder(tmp_path / "bad.rrd", model)
    rec._log("log", "Mesh3D")  # not one the writer builds
    with pytest.raises(RuntimeError, match="cannot log 'Mesh3D'"):
        rec.close()
    _record(tmp_path / "next.rrd")  # the writer goes on with the next recording
    assert _rows(tmp_path / "next.rrd")["/world/bodies/box"] > 50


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
    assert _rows(tmp_path / "after.rrd")["/world/bodies/box"] > 50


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
            if rows["/world/bodies/box"] >= 90:
                break
        except Exception:  # still being written
            pass
        time.sleep(0.2)
    assert rows["/world/bodies/box"] >= 90  # (nearly) every sample: the box falls
    positions = [c for c in rr.chunk.RrdReader(path).stream()
                 if c.entity_path == "/world/bodies/box" and not c.is_static]
    assert positions and np.isfinite(
        positions[0].to_record_batch().column("Transform3D:translation").to_pylist()[0][0]
    ).all()
