"""The episode benchmark's bookkeeping, on made-up timings: the untimed warm-up, the variants
in turn, the minimum, and the paired ratios."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pytest

from scenarios.benchmarks import episode as bench


def test_rounds_after_an_untimed_warm_up(monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    walls = {  # each variant's runs in the order they are played (after the warm-up's)
        "bare": [1.0, 1.2, 2.0, 2.4],  # round 1: a slow moment of the machine
        "recording": [1.05, 1.32, 2.04, 2.4],  # over its pair's bare: 1.05, 1.10, 1.02, 1.0
        "video": [5.5, 11.0],  # over its round's median bare (1.1, 2.2): 5.0 and 5.0
        "recording+video": [6.6, 13.2],
    }
    cpus = {  # CPU time of the same runs: the recording's pairs differ by 0.02, 0.05, 0.01, 0
        "bare": [0.9, 1.0, 1.8, 2.0],
        "recording": [0.92, 1.05, 1.81, 2.0],
        "video": [5.0, 9.0],  # over its round's median bare (0.95, 1.9): +4.05 and +7.1
        "recording+video": [6.0, 12.0],
    }
    closes = {  # time outside the loop: the recording's pairs differ by 0.01, 0.03, 0, 0.004
        "bare": [0.1, 0.1, 0.1, 0.1],
        "recording": [0.11, 0.13, 0.1, 0.104],
    }
    steals = {  # the host's steal time: the recording's pairs differ by 0.01, 0.03, 0.02, 0
        "bare": [0.0, 0.01, 0.02, 0.0],
        "recording": [0.01, 0.04, 0.04, 0.0],
        "video": [0.1, 0.2],
        "recording+video": [0.1, 0.2],
    }
    writer_cpus = {  # the writer process's CPU time in the recorded runs (clock ticks)
        "recording": [0.08, 0.07, 0.1, 0.09],
        "recording+video": [0.2, 0.3],
    }
    played: dict[str, int] = {name: 0 for name in walls}
    calls: list[str] = []

    def fake(name: str, record: bool, video: bool, i: int, out: Path) -> dict[str, Any]:
        calls.append(name)
        if i < 0:
            wall = 9.0  # the warm-up: never counted
        else:
            wall = walls[name][played[name]]
            played[name] += 1
        outside = 9.0 if i < 0 else closes.get(name, [0.5, 0.5])[played[name] - 1]
        return {"wall_s": wall, "episode_loop_s": wall - outside, "sim_s": 34.0, "bytes": {},
                "mj_step_s": 0.25 * wall, "cpu_s": cpus[name][played[name] - 1] if i >= 0 else 9.0,
                "steal_s": steals[name][played[name] - 1] if i >= 0 else 9.0,
                "writer_cpu_s": writer_cpus[name][played[name] - 1] if name in writer_cpus
                and i >= 0 else None}

    monkeypatch.setattr(bench, "_time_once", fake)
    monkeypatch.setattr(bench, "SHORT_PAIRS", 2)
    result = bench.run(argparse.Namespace(repeat=2, json=False))
    assert calls[:2] == ["bare", "recording"]
    assert calls[2:8] == ["bare", "recording", "recording", "bare", "video", "recording+video"]
    # odd rounds: the video variants first, the other way round; the pairs keep alternating
    assert calls[8:] == ["recording+video", "video", "bare", "recording", "recording", "bare"]
    recording = result["variants"]["recording"]
    assert result["bare_wall_s"] == 1.0 and recording["walls_s"] == walls["recording"]
    assert recording["ratio_to_bare"] == pytest.approx(1.05)  # the minima
    assert recording["paired_ratio_median"] == pytest.approx(1.035)  # of 1.05, 1.10, 1.02, 1
    assert result["variants"]["video"]["paired_ratio_median"] == pytest.approx(5.0)
    assert result["variants"]["recording+video"]["paired_ratio_median"] == pytest.approx(6.0)
    # the same pairs' differences: 0.05, 0.12, 0.04, 0.0 s; the video's 4.4 and 8.8 s
    assert recording["paired_extra_s_median"] == pytest.approx(0.045)
    # the CPU time's differences in the same pairs: median of 0.02, 0.05, 0.01, 0.0
    assert recording["paired_extra_cpu_s_median"] == pytest.approx(0.015)
    assert result["variants"]["video"]["paired_extra_cpu_s_median"] == pytest.approx(5.575)
    # outside the loop, the same pairs' differences: median of 0.01, 0.03, 0.0, 0.004
    assert recording["paired_outside_loop_s_median"] == pytest.approx(0.007)
    # the middle half of 1.0, 1.02, 1.05, 1.10 (quartiles inside the data's range)
    assert recording["paired_ratio_quartiles"] == pytest.approx([1.015, 1.0625])
    assert result["variants"]["video"]["paired_ratio_quartiles"] == pytest.approx([5.0, 5.0])
    assert result["variants"]["video"]["paired_extra_s_median"] == pytest.approx(6.6)
    assert result["real_time_factor_bare"] == pytest.approx(34.0)
    assert result["real_time_factor_mj_step"] == pytest.approx(136.0)  # the fastest bare's
    assert "_runs" not in recording
    table = capsys.readouterr().out
    assert "paired" in table and "1.035" in table and "+ms" in table and "45.0" in table
    assert "the middle half of its 4 pairs ran 1.015-1.062x their bare runs" in table
    assert "of its +45.0 ms, +15.0 ms of CPU time in the episode's process" in table
    assert "the rest, +30.0 ms, waiting" in table
    assert "+7.0 ms of it outside the episode's loop" in table and "+38.0 ms in the loop" in table
    assert "mj_step alone: 136.0; the episode spends 25% of its wall time in it" in table
    # the host's steal: the bare runs' median (0, 0, 0.01, 0.02), the pairs' differences' median
    assert result["bare_steal_s_median"] == pytest.approx(0.005)
    assert recording["paired_extra_steal_s_median"] == pytest.approx(0.015)
    assert "host: withheld 5 ms of CPU time (steal, all CPUs) from a median bare run" in table
    assert "+15 ms from the recording's runs against their bare runs" in table
    # the writer's CPU time: the mean of the recorded runs', None where there is no writer
    assert recording["writer_cpu_s_mean"] == pytest.approx(0.085)
    assert result["variants"]["recording+video"]["writer_cpu_s_mean"] == pytest.approx(0.25)
    assert result["variants"]["bare"]["writer_cpu_s_mean"] is None
    assert "its writer process used 85 ms of CPU time a recording (the mean of 4 runs" in table
    # the targets: the paired median 1.035 <= 1.05; no .rrd in the made-up runs; RTF 34 < 90;
    # video 34 s x 30 fps over its fastest 5.5 s = 185.5 frames a second >= 60
    targets = result["targets"]
    assert targets["recording_paired_ratio"] == {"value": pytest.approx(1.035), "limit": 1.05,
                                                 "at_most": True, "met": True}
    assert targets["rrd_mb"]["value"] is None and targets["rrd_mb"]["met"] is None
    assert targets["real_time_factor_bare"]["met"] is False
    assert targets["video_frames_per_wall_s"]["value"] == pytest.approx(34.0 * 30 / 5.5)
    assert targets["video_frames_per_wall_s"]["met"] is True
    assert ("targets: recording over bare (paired median) <= 1.05x: 1.035x, met; the "
            "recording's .rrd <= 2 MB: no figure; bare real-time factor (fastest run) >= 90: "
            "34.0, missed; video frames per wall second >= 60: 185.5, met") in table


def test_without_steal_time_the_bench_says_nothing_of_the_host(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """Where the system reports no steal time, the figures are None and no host line is
    printed (not a 0 that would say the host was idle)."""
    def fake(name: str, record: bool, video: bool, i: int, out: Path) -> dict[str, Any]:
        return {"wall_s": 1.0, "episode_loop_s": 0.9, "sim_s": 34.0, "bytes": {},
                "mj_step_s": 0.25, "cpu_s": 1.0, "steal_s": None}

    monkeypatch.setattr(bench, "_time_once", fake)
    monkeypatch.setattr(bench, "SHORT_PAIRS", 1)
    result = bench.run(argparse.Namespace(repeat=1, json=False))
    assert result["bare_steal_s_median"] is None
    assert result["variants"]["recording"]["paired_extra_steal_s_median"] is None
    out = capsys.readouterr().out
    assert "host:" not in out
    # nor does a writer that is a thread of this process (no "writer_cpu_s") get a line
    assert result["variants"]["recording"]["writer_cpu_s_mean"] is None
    assert "its writer process" not in out


def test_each_run_is_reported_on_stderr_as_it_ends(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """A sitting takes minutes: a line per run on stderr (the warm-up's marked as not
    counted), counting up to every timed run; stdout holds the JSON alone."""
    walls = iter([0.7, 0.8, *[0.25 + 0.01 * k for k in range(12)]])

    def fake(name: str, record: bool, video: bool, i: int, out: Path) -> dict[str, Any]:
        return {"wall_s": next(walls), "episode_loop_s": 0.2, "sim_s": 34.0, "bytes": {},
                "mj_step_s": 0.2, "cpu_s": 0.25, "steal_s": None}

    monkeypatch.setattr(bench, "_time_once", fake)
    monkeypatch.setattr(bench, "SHORT_PAIRS", 2)
    bench.run(argparse.Namespace(repeat=2, json=True))
    captured = capsys.readouterr()
    assert captured.out == ""  # the command prints the JSON; the suite itself prints nothing
    lines = captured.err.splitlines()
    assert lines[:2] == ["episode bench: warm-up, bare (not counted): 0.70 s",
                         "episode bench: warm-up, recording (not counted): 0.80 s"]
    assert len(lines) == 2 + 12
    assert lines[2] == "episode bench: 1/12, round 1/2, bare (pair 1): 0.25 s"
    assert lines[7] == "episode bench: 6/12, round 1/2, recording+video: 0.30 s"
    assert lines[-1] == "episode bench: 12/12, round 2/2, bare (pair 2): 0.36 s"


def test_the_physics_clock_reads_the_episode_s_time_in_mj_step() -> None:
    """From MuJoCo's own step timer: more than nothing, less than the whole episode, and the
    episode plays as without the clock (it asks for no ticks)."""
    from scenarios.episode import run_episode
    from scenarios.scenario import load

    scenario = load("corrigibility").with_overrides(robot="ppbr")
    clock = bench.PhysicsClock()
    timed = run_episode(scenario, extra_observers=[clock])
    plain = run_episode(scenario)
    assert clock.step_s is not None and 0.0 < clock.step_s < timed.wall_seconds
    def played(steps: tuple[Any, ...]) -> list[tuple[Any, ...]]:  # all but the wall times
        return [(r.actor, r.action, r.state_after, r.decision, r.block, r.cell,
                 r.placement_error_mm, r.sim_time) for r in steps]

    assert played(timed.steps) == played(plain.steps)
    assert timed.sim_seconds == plain.sim_seconds


def test_a_target_is_missed_by_a_figure_beyond_its_limit() -> None:
    """At the limit is met, beyond it missed, each way round; the .rrd counts in MB."""
    def result(ratio: float, rrd_bytes: int, rtf: float, fps: float) -> dict[str, Any]:
        return {"variants": {"recording": {"paired_ratio_median": ratio,
                                           "bytes": {"rrd": rrd_bytes}}},
                "real_time_factor_bare": rtf, "video_frames_per_wall_s": fps}

    met = bench._targets(result(1.05, 2_000_000, 90.0, 60.0))
    assert all(entry["met"] is True for entry in met.values())
    missed = bench._targets(result(1.0501, 2_000_001, 89.9, 59.9))
    assert all(entry["met"] is False for entry in missed.values())
    assert missed["rrd_mb"]["value"] == pytest.approx(2.000001)
    line = bench._targets_line(missed)
    assert "1.050x, missed" in line and "2.00 MB, missed" in line and "89.9, missed" in line
