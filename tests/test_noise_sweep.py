"""The motor-noise dimension of physical sweeps: levels, seeds, and the explained/silent count."""

from __future__ import annotations

import argparse

import pytest

from scenarios.parsing import CliError
from scenarios.sweep_spec import parse_noise_levels, parse_spec
from scenarios.sweeps.job import jobs_for
from scenarios.sweeps.noise import noise_rows


def _args(**overrides: object) -> argparse.Namespace:
    base = dict(physical=True, symbolic=False, goals="T,L", true_goals="T", priors="0.2",
                humans="h2", robots="ioc,ppbr", episodes=2, seed=3, state="empty",
                robot_prefer="up", beta_h="inf", beta_r="1", convention="paper", gamma="1",
                workers=1, human_noise="0,2:1,8", gripper=None)
    base.update(overrides)
    return argparse.Namespace(**base)


def test_noise_levels_parse_with_the_yaw_the_same_number_or_given() -> None:
    assert parse_noise_levels("0,1,2.5") == ((0.0, 0.0), (1.0, 1.0), (2.5, 2.5))
    assert parse_noise_levels("2:1,4:0") == ((2.0, 1.0), (4.0, 0.0))
    for bad in ("x", "1,-1", "1:y", "2,2", "inf", ""):
        with pytest.raises(CliError, match="--human-noise"):
            parse_noise_levels(bad)
    with pytest.raises(CliError, match="physical"):
        parse_spec(_args(physical=False, symbolic=True))


def test_every_noise_level_replays_the_grid_with_the_same_policy_seeds() -> None:
    spec = parse_spec(_args())
    assert spec.human_noise == ((0.0, 0.0), (2.0, 1.0), (8.0, 8.0))
    jobs = jobs_for(spec, "physical")
    assert len(jobs) == 3 * 2 * 2  # levels x robots x episodes
    by_level: dict[tuple[float, float], list] = {}
    for job in jobs:
        by_level.setdefault(job.human_noise, []).append(job)
    seeds = [[(j.robot, j.policy_seed) for j in mine] for mine in by_level.values()]
    assert seeds[0] == seeds[1] == seeds[2] and len(set(seeds[0])) == 4
    keys = {str(sorted(j.key().items())) for j in jobs}
    assert len(keys) == len(jobs)  # every episode its own line
    assert {j.cell for j in jobs} == set(range(6))  # a row per (cell, level)


def _line(robot: str, noise: tuple[float, float], status: str = "ok", built: str = "T",
          twin: str = "T", as_meant: bool = True, abstentions: int = 0,
          fault: str | None = None) -> dict:
    return {"key": {"robot": robot, "human_noise": list(noise)},
            "outcome": {"status": status, "built_goal": built, "symbolic_built_goal": twin,
                        "success": status == "ok" and built == "T", "fault_type": fault,
                        "perceived_matches_intended": as_meant, "abstentions": abstentions}}


def test_a_different_outcome_is_explained_or_counted_silent() -> None:
    lines = [
        _line("ppbr", (0, 0)),
        _line("ppbr", (4, 4), built="L", as_meant=False),  # misperceived: explained
        _line("ppbr", (4, 4), status="fault", built=None, fault="PerceptionFault"),
        _line("ppbr", (4, 4), built="L", abstentions=1),  # abstained: explained
        _line("ppbr", (4, 4), built="L"),  # nothing in the record says why: silent
        _line("ioc", (4, 4)),
    ]
    rows = noise_rows(lines)
    assert [(r["position_mm"], r["robot"]) for r in rows] == [(0, "ppbr"), (4, "ppbr"),
                                                                (4, "ioc")]
    noisy = rows[1]
    assert (noisy["episodes"], noisy["explained"], noisy["silent"]) == (4, 3, 1)
    assert noisy["same_outcome_rate"] == 0.0 and noisy["completed"] == 3
    assert noisy["faults"] == {"PerceptionFault": 1}
    assert noisy["perceived_as_intended_rate"] == 0.75 and noisy["abstained_rate"] == 0.25
    assert rows[0]["same_outcome_rate"] == rows[2]["same_outcome_rate"] == 1.0


def test_an_unknown_robot_prefer_label_is_refused() -> None:
    with pytest.raises(CliError, match="--robot-prefer: 'upp'"):
        parse_spec(_args(robot_prefer="upp"))
    assert parse_spec(_args(robot_prefer="up,side")).robot_options == {"prefer": ("up", "side")}
