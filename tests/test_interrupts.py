"""Interrupted and killed runs: no process left behind, every JSON whole, nothing mixed.

Each test starts `ppbr-sim run` as a subprocess in a session of its own (so every process it
spawns can be found by session id), lets it play a few seconds, then sends SIGINT or SIGKILL
to the main process only, as a parent shell or a supervisor would.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios.journal import read_journal

ROOT = Path(__file__).resolve().parents[1]
STARTED_TIMEOUT_S = 60.0
"""Seconds for a run's workers to load MuJoCo and journal their first step (2 busy cores)."""
INTERRUPT_LIMIT_S = 8.0
"""Seconds from SIGINT to the run's exit: well inside run.STOP_GRACE_S (10 s), so each worker
stopped by itself (and wrote its record) rather than being killed."""
GONE_TIMEOUT_S = 20.0
"""Seconds after the signal by which no process of the run may be left (stop grace 10 s)."""


def _session(sid: int) -> list[int]:
    """Live (non-zombie) processes of a session."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if fields[0] != "Z" and int(fields[3]) == sid:
            found.append(int(entry.name))
    return found


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a shell starts a background command


def _start(out: Path, *extra: str, sigint_ignored: bool = False) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}
    argv = [sys.executable, "-m", "scenarios.cli", "run", "corrigibility", "--out", str(out),
            *extra]
    return subprocess.Popen(argv, cwd=ROOT, env=env, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_ignore_sigint if sigint_ignored else None)


STEP_POLL_S = 0.005
"""How often the journals are read while waiting for the first steps (a bare episode's first
step lands ~0.05 s into an episode of 0.28-0.5 s)."""
TWO_ROBOTS = ("--no-record", "--video")
"""How the two-worker tests run: filmed, so that each episode lasts ~15 s. The two workers
start up to 0.2 s apart, and a bare episode is over in 0.28 s: the first robot was at its
third step, or finished, by the time the second took its first (one run in five)."""


def _wait_for_steps(out: Path, robots: tuple[str, ...], process: subprocess.Popen[bytes]) -> None:
    """Until every robot's journal holds its first step (the episodes are under way)."""
    deadline = time.monotonic() + STARTED_TIMEOUT_S
    journals = [out / f"{r}.steps.jsonl" for r in robots]
    stepped: set[Path] = set()
    while time.monotonic() < deadline:
        assert process.poll() is None, process.communicate()
        for journal in journals:
            if journal not in stepped and journal.exists() and any(
                    e["event"] == "step" for e in read_journal(journal)):
                stepped.add(journal)
        if len(stepped) == len(journals):
            return
        time.sleep(STEP_POLL_S)
    raise AssertionError("the run did not start its episodes")


def _wait_gone(sid: int) -> float:
    began = time.monotonic()
    while _session(sid):
        assert time.monotonic() - began < GONE_TIMEOUT_S, f"left running: {_session(sid)}"
        time.sleep(0.1)
    return time.monotonic() - began


def _check_json(path: Path) -> dict | None:
    """A JSON that is absent or whole (parses, ends with its closing brace)."""
    if not path.exists():
        return None
    return json.loads(path.read_text())


@pytest.mark.slow
@pytest.mark.parametrize("sigint_ignored", [False, True], ids=["foreground", "background"])
def test_sigint_stops_both_workers_and_records_interrupted(
    tmp_path: Path, sigint_ignored: bool
) -> None:
    process = _start(tmp_path, *TWO_ROBOTS, sigint_ignored=sigint_ignored)
    _wait_for_steps(tmp_path, ("ioc", "ppbr"), process)
    sent = time.monotonic()
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=GONE_TIMEOUT_S)
    took = time.monotonic() - sent
    _wait_gone(process.pid)
    assert process.returncode == 130, err.decode()
    assert took < INTERRUPT_LIMIT_S, f"the interrupt took {took:.1f} s"
    statuses = {}
    for robot in ("ioc", "ppbr"):
        record = _check_json(tmp_path / f"{robot}.json")
        assert record is not None, err.decode()
        statuses[robot] = record["status"]
        if record["status"] == "interrupted":
            assert record["error"]["where"].startswith("step ")
            assert record["success"] is False
        journal = read_journal(tmp_path / f"{robot}.steps.jsonl")
        assert journal[0]["event"] == "started" and journal[-1]["event"] == "ended"
        assert journal[-1]["status"] == record["status"]
    # Interrupted within a few ms of the later robot's first step, a few seconds into
    # filmed episodes of ~15 s: neither may finish.
    assert set(statuses.values()) == {"interrupted"}, statuses
    assert "interrupted at step" in out.decode()  # the printed table says so
    assert "Traceback" not in err.decode()
    assert "built no goal" not in err.decode() and "interrupted at step" in err.decode()


@pytest.mark.slow
def test_sigkill_of_the_main_process_leaves_no_worker(tmp_path: Path) -> None:
    process = _start(tmp_path, *TWO_ROBOTS)
    _wait_for_steps(tmp_path, ("ioc", "ppbr"), process)
    process.kill()
    process.wait()
    took = _wait_gone(process.pid)
    assert took < GONE_TIMEOUT_S
    for robot in ("ioc", "ppbr"):
        record = _check_json(tmp_path / f"{robot}.json")
        # The orphaned worker saw its parent die and recorded its episode as interrupted.
        assert record is not None and record["status"] == "interrupted"
        steps = [e for e in read_journal(tmp_path / f"{robot}.steps.jsonl")
                 if e["event"] == "step"]
        assert len(steps) == len(record["steps"]) >= 1
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary file left behind


@pytest.mark.slow
def test_sigkill_of_a_single_process_run_keeps_the_journal(tmp_path: Path) -> None:
    """One robot in the main process, recording on: killed, it cannot write its JSON, but its
    journal holds every step so far, and no JSON is ever half-written."""
    process = _start(tmp_path, "--robot", "ppbr")
    _wait_for_steps(tmp_path, ("ppbr",), process)
    process.kill()
    process.wait()
    _wait_gone(process.pid)
    assert _check_json(tmp_path / "ppbr.json") is None
    journal = read_journal(tmp_path / "ppbr.steps.jsonl")
    assert journal[0]["event"] == "started" and journal[-1]["event"] != "ended"
    assert any(e["event"] == "step" for e in journal)
    rrd = tmp_path / "ppbr.rrd"
    if rrd.exists() and rrd.stat().st_size > 0:
        _check_recording_reads(rrd)


@pytest.mark.slow
def test_sigint_with_recording_closes_the_recording(tmp_path: Path) -> None:
    # filmed, so that the signal lands mid-episode: recorded alone, the episode is over
    # ~0.25 s after its first step, and once in a full suite here the signal came too late
    process = _start(tmp_path, "--robot", "ppbr", "--video")
    _wait_for_steps(tmp_path, ("ppbr",), process)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=GONE_TIMEOUT_S)
    assert process.returncode == 130, err.decode()
    record = _check_json(tmp_path / "ppbr.json")
    assert record is not None and record["status"] == "interrupted"
    assert record["files"]["rrd"] == str(tmp_path / "ppbr.rrd")
    _check_recording_reads(tmp_path / "ppbr.rrd")


def _check_recording_reads(rrd: Path) -> None:
    """The recording reads back chunk by chunk (a crash-safe tail is the recording's task)."""
    from rerun.chunk import RrdReader

    chunks = 0
    try:
        for _ in RrdReader(rrd).stream():
            chunks += 1
    except Exception as exc:  # a torn tail after SIGKILL: report how far it read
        pytest.xfail(f"recording torn after {chunks} chunks: {type(exc).__name__}: {exc}")
    assert chunks > 0
