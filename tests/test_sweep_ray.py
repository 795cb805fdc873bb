"""The Ray backend: the same lines as the process pool and as one worker, dead actors recorded,
and --address joining a head started here (loopback only). Slow: Ray starts in seconds."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from scenarios.cli import main
from scenarios.sweeps.job import CRASH_ENV
from scenarios.sweeps.store import read_lines

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
SYMBOLIC = ["sweep", "--symbolic", "--priors", "0.2,0.6", "--humans", "h2,h0", "--episodes", "3"]
# three-block goals: the cheapest whole physical episodes (3 placements), none unreachable
PHYSICAL = ["sweep", "--physical", "--goals", "I3-lying,V-upright", "--true-goals", "I3-lying",
            "--priors", "0.2", "--robots", "ioc,ppbr"]


def comparable(path: Path) -> list[str]:
    """A sweep's lines, timing aside, sorted."""
    out = []
    for record in read_lines(path / "episodes.jsonl"):
        record.pop("timing")
        out.append(json.dumps(record, sort_keys=True))
    return sorted(out)


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    """One local instance for the module: the backend uses it, and leaves it running."""
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()


def _sweep(argv: list[str], out: Path, *extra: str) -> int:
    return main([*argv, "--out", str(out), "--json", *extra])


def test_ray_symbolic_lines_match_the_pool_and_one_worker(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    assert not ray.is_initialized()  # first in the module: the sweep starts its own instance
    assert _sweep(SYMBOLIC, tmp_path / "one") == 0
    assert _sweep(SYMBOLIC, tmp_path / "pool", "--workers", "2") == 0
    assert _sweep(SYMBOLIC, tmp_path / "ray", "--backend", "ray") == 0
    assert not ray.is_initialized()  # ... and stops it
    assert f"backend ray x{os.cpu_count()}" in capsys.readouterr().err  # sized to the machine
    one = comparable(tmp_path / "one")
    assert len(one) == 2 * 2 * 2 * 2 * 3
    assert comparable(tmp_path / "pool") == one
    assert comparable(tmp_path / "ray") == one


def test_ray_physical_lines_match_the_pool_and_one_worker(
    tmp_path: Path, capsys: pytest.CaptureFixture, local_ray: None
) -> None:
    assert _sweep(PHYSICAL, tmp_path / "one", "--workers", "1") == 0
    assert _sweep(PHYSICAL, tmp_path / "pool", "--workers", "2") == 0
    assert _sweep(PHYSICAL, tmp_path / "ray", "--backend", "ray") == 0
    capsys.readouterr()
    result = json.loads((tmp_path / "ray" / "summary.json").read_text())
    one = comparable(tmp_path / "one")
    assert len(one) == 2
    assert comparable(tmp_path / "pool") == one
    assert comparable(tmp_path / "ray") == one
    assert result["agreement"] == {"compared": 2, "agree": 2}
    workers = {r["timing"]["worker"] for r in read_lines(tmp_path / "ray" / "episodes.jsonl")}
    assert all(":" in w for w in workers)


def test_a_ray_actor_that_dies_is_recorded_and_the_sweep_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture, local_ray: None,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv(CRASH_ENV, "3:1")
    assert _sweep(SYMBOLIC, tmp_path, "--backend", "ray") == 0
    capsys.readouterr()
    result = json.loads((tmp_path / "summary.json").read_text())
    lines = read_lines(tmp_path / "episodes.jsonl")
    assert len(lines) == 48
    (bad,) = [r for r in lines if r["outcome"]["status"] != "ok"]
    assert (bad["key"]["cell"], bad["key"]["k"]) == (3, 1)
    assert bad["outcome"]["fault_type"] == "WorkerDied" and bad["attempts"] == 2
    assert "Ray actor died" in bad["outcome"]["error"]
    assert result["errors"] == {"WorkerDied": 1} and result["retries"] >= 1


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_address_joins_a_head_started_here(tmp_path: Path) -> None:
    import secrets
    import shutil

    port = _free_port()
    token = tmp_path / "auth_token"  # token auth, as the README's cluster section sets it up
    token.write_text(secrets.token_hex(32))
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RAY_USAGE_STATS_ENABLED": "0",
           "RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN_PATH": str(token)}
    temp = tempfile.mkdtemp(prefix="ray-", dir="/tmp")  # short: Ray's socket paths have a limit
    # --block keeps the head in this process group: stopping it stops only this head (a plain
    # `ray stop` would stop every Ray instance on the machine, other users' too)
    head = subprocess.Popen(
        ["ray", "start", "--head", f"--port={port}", "--node-ip-address=127.0.0.1",
         "--num-cpus=1", "--include-dashboard=false", f"--temp-dir={temp}", "--block"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, start_new_session=True,
    )
    try:
        out = tmp_path / "joined"
        argv = [sys.executable, "-m", "scenarios.cli", *SYMBOLIC, "--backend", "ray",
                "--address", f"127.0.0.1:{port}", "--out", str(out), "--json"]
        deadline = time.monotonic() + 60
        while True:  # the head takes seconds to listen
            run = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120)
            if run.returncode == 0 or time.monotonic() > deadline:
                break
            time.sleep(2)
        assert run.returncode == 0, run.stderr[-2000:]
        assert "backend ray x1" in run.stderr  # the head's one CPU, not this machine's two
        assert len(read_lines(out / "episodes.jsonl")) == 48
        wrong = {**env, "RAY_AUTH_TOKEN_PATH": str(tmp_path / "other")}
        (tmp_path / "other").write_text(secrets.token_hex(32))
        denied = subprocess.run([*argv[:-3], "--out", str(tmp_path / "denied")], env=wrong,
                                capture_output=True, text=True, timeout=120)
        assert denied.returncode == 2, denied.stderr[-2000:]  # without the head's token: refused
        assert "cannot join the Ray cluster" in denied.stderr
    finally:
        os.killpg(head.pid, signal.SIGTERM)  # this head's group only; its workers follow it
        try:
            head.wait(5)
        except subprocess.TimeoutExpired:  # `ray start --block` lingers in its own cleanup
            os.killpg(head.pid, signal.SIGKILL)
            head.wait()
        shutil.rmtree(temp, ignore_errors=True)
