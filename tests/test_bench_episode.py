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
    walls = {  # by round (-1: the warm-up's bare and recording, never counted)
        -1: {"bare": 9.0, "recording": 9.0},
        0: {"bare": 1.0, "recording": 1.10, "video": 5.0, "recording+video": 5.5},
        1: {"bare": 2.0, "recording": 2.08, "video": 6.0, "recording+video": 6.6},  # slow
        2: {"bare": 1.2, "recording": 1.26, "video": 5.1, "recording+video": 5.6},
    }
    calls: list[tuple[str, int]] = []

    def fake(name: str, record: bool, video: bool, i: int, out: Path) -> dict[str, Any]:
        calls.append((name, i))
        wall = walls[i][name]
        return {"wall_s": wall, "episode_loop_s": 0.0, "sim_s": 34.0, "bytes": {},
                "mj_step_s": 0.25 * wall}

    monkeypatch.setattr(bench, "_time_once", fake)
    result = bench.run(argparse.Namespace(repeat=3, json=False))
    assert calls[:2] == [("bare", -1), ("recording", -1)]
    in_turn = ["bare", "recording", "video", "recording+video"]
    assert [n for n, _ in calls[2:6]] == in_turn
    assert [n for n, _ in calls[6:10]] == in_turn[::-1]  # odd rounds: the other way round
    assert [n for n, _ in calls[10:]] == in_turn
    recording = result["variants"]["recording"]
    assert result["bare_wall_s"] == 1.0 and recording["walls_s"] == [1.10, 2.08, 1.26]
    assert recording["ratio_to_bare"] == pytest.approx(1.10 / 1.0)  # the minima
    assert recording["paired_ratio_median"] == pytest.approx(1.05)  # of 1.10, 1.04, 1.05
    assert result["real_time_factor_bare"] == pytest.approx(34.0)
    assert result["real_time_factor_mj_step"] == pytest.approx(136.0)  # the fastest bare's
    table = capsys.readouterr().out
    assert "paired" in table and "1.050" in table
    assert "mj_step alone: 136.0; the episode spends 25% of its wall time in it" in table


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
