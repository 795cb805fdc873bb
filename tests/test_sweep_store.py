"""Sweeps streamed to DIR/episodes.jsonl: torn lines, --out checks, --resume after a kill,
--summarize from the file alone, dead and hung workers recorded (symbolic grids: cheap)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios.cli import main
from scenarios.sweeps.job import CRASH_ENV
from scenarios.sweeps.store import Store, read_lines

GRID = ["sweep", "--symbolic", "--priors", "0.2,0.6", "--humans", "h2", "--episodes", "3"]
EPISODES = 24  # 2 true goals x 2 priors x 2 robots = 8 cells, 3 episodes each
ROOT = Path(__file__).resolve().parents[1]


def comparable(path: Path) -> list[str]:
    """The lines of a sweep, timing aside, sorted: what must not depend on how it ran."""
    out = []
    for record in read_lines(path):
        record.pop("timing")
        out.append(json.dumps(record, sort_keys=True))
    return sorted(out)


def summary(path: Path) -> dict:
    data = json.loads((path / "summary.json").read_text())
    data.pop("wall_seconds")
    return data


def test_read_lines_ignores_a_torn_last_line_and_open_cuts_it(tmp_path: Path) -> None:
    path = tmp_path / "episodes.jsonl"
    path.write_text('{"a": 1}\n{"a": 2}\n{"a": 3, "tor')
    assert read_lines(path) == [{"a": 1}, {"a": 2}]
    store = Store(tmp_path)
    store.open()
    store.append({"a": 4})
    store.close()
    assert path.read_text() == '{"a": 1}\n{"a": 2}\n{"a": 4}\n'
    path.write_text('{"a": 1}\nnot json\n{"a": 2}\n')
    with pytest.raises(Exception, match="line 2"):
        read_lines(path)


def test_symbolic_out_streams_one_line_per_episode_and_summarize_rebuilds(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    assert main([*GRID, "--out", str(tmp_path), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    lines = read_lines(tmp_path / "episodes.jsonl")
    assert len(lines) == EPISODES
    key = lines[0]["key"]
    assert {"goals", "true_goal", "prior", "human", "robot", "seed", "cell", "k"} <= key.keys()
    assert lines[0]["outcome"]["status"] == "ok" and lines[0]["attempts"] == 1
    assert len({(r["key"]["cell"], r["key"]["k"]) for r in lines}) == EPISODES
    before = summary(tmp_path)
    for name in ("sweep.csv", "sweep.png", "summary.json"):
        (tmp_path / name).unlink()
    assert main(["sweep", "--summarize", str(tmp_path), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert summary(tmp_path) == before
    assert again["rows"] == result["rows"] and again["cross_play"] == result["cross_play"]
    assert (tmp_path / "sweep.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--seed", "-1"], "--seed must be an integer >= 0, got -1"),
        (["--out", "FILE"], "is a file, not a folder"),
        (["--out", "FILE/sub"], "is not a writable folder"),
        (["--resume", "NOWHERE"], "nothing to resume"),
        (["--record", "--out", "DIR"], "--record and --video need --physical"),
        (["--address", "127.0.0.1:1"], "--address needs --backend ray"),
        (["--episode-timeout", "0"], "--episode-timeout must be a positive number"),
    ],
)
def test_bad_sweep_options_exit_2_with_one_line_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture, argv: list[str], message: str
) -> None:
    (tmp_path / "FILE").write_text("not a folder")
    argv = [a.replace("FILE", str(tmp_path / "FILE")).replace("NOWHERE", str(tmp_path / "no"))
            .replace("DIR", str(tmp_path / "d")) for a in argv]
    assert main([*GRID, *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "d").exists() and not (tmp_path / "no").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_out_exits_2_before_any_work(tmp_path: Path, capsys: pytest.CaptureFixture):
    tmp_path.chmod(0o500)
    try:
        assert main([*GRID, "--out", str(tmp_path / "x")]) == 2
    finally:
        tmp_path.chmod(0o700)
    assert "is not a writable folder" in capsys.readouterr().err


def test_unwritable_out_exits_2_before_any_work_even_as_root(
    tmp_path: Path, capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    import tempfile

    def refuse(*args: object, **kwargs: object) -> None:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "NamedTemporaryFile", refuse)  # the write probe
    assert main([*GRID, "--out", str(tmp_path / "ro")]) == 2
    err = capsys.readouterr().err
    assert "is not a writable folder: Permission denied" in err and err.count("\n") == 1
    assert not (tmp_path / "ro").exists()


def test_out_that_holds_results_needs_resume_or_force(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    assert main([*GRID, "--out", str(tmp_path), "--json"]) == 0
    capsys.readouterr()
    assert main([*GRID, "--out", str(tmp_path)]) == 2
    assert "already holds a sweep's results" in capsys.readouterr().err
    assert len(read_lines(tmp_path / "episodes.jsonl")) == EPISODES
    # --resume with nothing left to run: no new line; other grid options must match
    assert main(["sweep", "--symbolic", "--resume", str(tmp_path), "--json"]) == 0
    assert len(read_lines(tmp_path / "episodes.jsonl")) == EPISODES
    assert main([*GRID[:-1], "5", "--resume", str(tmp_path)]) == 2
    assert "the folder's sweep has episodes 3" in capsys.readouterr().err
    assert main(["sweep", "--physical", "--resume", str(tmp_path)]) == 2
    assert "holds a symbolic sweep" in capsys.readouterr().err
    # --force starts over
    assert main([*GRID[:-1], "1", "--out", str(tmp_path), "--force", "--json"]) == 0
    assert len(read_lines(tmp_path / "episodes.jsonl")) == EPISODES // 3


def _sweep_process(out: Path, *extra: str, env: dict[str, str] | None = None) -> subprocess.Popen:
    full = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.Popen(
        [sys.executable, "-m", "scenarios.cli", *GRID, "--workers", "2", "--out", str(out),
         *extra],
        env=full, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
    )


def _wait_for_lines(path: Path, count: int, process: subprocess.Popen, limit_s: float) -> None:
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        if path.exists() and len(read_lines(path)) >= count:
            return
        assert process.poll() is None, process.stderr.read().decode() if process.stderr else ""
        time.sleep(0.1)
    raise AssertionError(f"fewer than {count} lines after {limit_s} s")


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGINT])
def test_killed_sweep_resumes_to_one_line_per_episode_and_the_same_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture, how: signal.Signals
) -> None:
    whole = tmp_path / "whole"
    assert main([*GRID, "--out", str(whole), "--json"]) == 0
    capsys.readouterr()
    cut = tmp_path / "cut"
    # episode (5, 0) hangs: its batch never returns, so the kill lands mid-sweep
    process = _sweep_process(cut, env={CRASH_ENV: "5:0:hang"})
    try:
        _wait_for_lines(cut / "episodes.jsonl", EPISODES // 2, process, 120.0)
        if how == signal.SIGKILL:
            os.killpg(process.pid, signal.SIGKILL)  # the driver and its workers, at once
        else:
            process.send_signal(signal.SIGINT)  # the driver alone: it stops its workers
        code = process.wait(60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert code == (-signal.SIGKILL if how == signal.SIGKILL else 130)
    partial = read_lines(cut / "episodes.jsonl")
    assert EPISODES // 2 <= len(partial) < EPISODES
    with (cut / "episodes.jsonl").open("a") as handle:
        handle.write('{"mode": "symbolic", "key": {"cel')  # a write the kill cut short
    assert main(["sweep", "--symbolic", "--resume", str(cut), "--workers", "2", "--json"]) == 0
    capsys.readouterr()
    assert comparable(cut / "episodes.jsonl") == comparable(whole / "episodes.jsonl")
    assert summary(cut) == summary(whole)


@pytest.mark.slow
def test_dead_and_hung_workers_become_error_lines_and_the_sweep_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CRASH_ENV, "1:0,2:2:hang")
    argv = [*GRID, "--workers", "2", "--episode-timeout", "2", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    lines = read_lines(tmp_path / "episodes.jsonl")
    assert len(lines) == EPISODES
    bad = {(r["key"]["cell"], r["key"]["k"]): r for r in lines if r["outcome"]["status"] != "ok"}
    assert set(bad) == {(1, 0), (2, 2)}
    died, hung = bad[(1, 0)], bad[(2, 2)]
    assert died["outcome"]["fault_type"] == "WorkerDied" and died["attempts"] == 2
    assert "exited with status 70" in died["outcome"]["error"]
    assert hung["outcome"]["fault_type"] == "EpisodeTimeout"
    assert result["errors"] == {"WorkerDied": 1, "EpisodeTimeout": 1}
    assert result["retries"] > 0
    rows = {r["true_goal"] + r["human"] + r["robot"] + str(r["prior"]): r for r in result["rows"]}
    assert rows["Th2ppbr0.2"]["errors"] == 1 and rows["Th2ppbr0.2"]["episodes"] == 3


@pytest.mark.slow  # seconds: the four 15 x 15 panels of its PNG
def test_the_shipped_four_block_study_summarizes_from_its_lines(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    import shutil

    study = tmp_path / "study"
    shutil.copytree(ROOT / "data" / "study-4block-pairs", study)
    assert main(["sweep", "--summarize", str(study), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["episodes"] == 105 * 2 * 2  # goal pairs x true goals x robots
    assert result["agreement"] == {"compared": 396, "agree": 396}
    assert result["faults"] == {"UnreachableTarget": 24}
    faulted = {r["true_goal"] for r in result["rows"] if r["faults"]}
    assert faulted == {"O-flat"}  # the square's last block has neighbours on both axes
