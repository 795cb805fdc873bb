"""`ppbr-sim place` (argument parsing and --json keys) and `ppbr-sim bench` (suite parsing)."""

from __future__ import annotations

import json
import math

import pytest

from scenarios.cli import build_parser, main
from scenarios.commands.bench import SUITES

PLACE_KEYS = {
    "trials", "success_rate", "position_error_mm", "yaw_error_deg", "real_time_factor",
    "ik_solve_ms", "failed_trials", "gripper", "outlier_limits", "outliers", "robot_placements",
}  # fmt: skip


def test_place_parses_its_options() -> None:
    args = build_parser().parse_args(
        ["place", "--trials", "3", "--seed", "7", "--start", "5", "--json"]
    )
    assert (args.command, args.trials, args.seed, args.start, args.json) == (
        "place", 3, 7, 5, True,
    )  # fmt: skip
    defaults = build_parser().parse_args(["place"])
    assert (defaults.trials, defaults.seed, defaults.start, defaults.json) == (20, 0, 0, False)


@pytest.mark.parametrize(
    ("argv", "named"), [(["--trials", "0"], "--trials"), (["--start", "-1"], "--start")]
)
def test_place_rejects_bad_counts(
    capsys: pytest.CaptureFixture[str], argv: list[str], named: str
) -> None:
    assert main(["place", *argv]) == 2
    err = capsys.readouterr().err
    assert named in err and err.count("\n") == 1


def test_place_rejects_a_count_that_is_not_an_integer(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["place", "--trials", "many"]) == 2
    err = capsys.readouterr().err
    assert "'many'" in err and len(err.strip().splitlines()) == 1


def test_place_one_trial_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["place", "--trials", "1", "--seed", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == PLACE_KEYS
    assert out["trials"] == 1
    assert out["success_rate"] in (0.0, 1.0)
    assert out["failed_trials"] == ([] if out["success_rate"] == 1.0 else [0])
    for key in ("position_error_mm", "yaw_error_deg"):
        stats = out[key]
        assert set(stats) == {"median", "max"}
        assert 0.0 <= stats["median"] <= stats["max"], key
    assert set(out["ik_solve_ms"]) == {"median", "p99"}
    assert 0.0 < out["ik_solve_ms"]["median"] <= out["ik_solve_ms"]["p99"]
    assert out["real_time_factor"] > 0.0 and math.isfinite(out["real_time_factor"])


def test_bench_help_lists_every_suite(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["bench", "--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert SUITES, "no benchmark suites"
    for name in SUITES:
        assert f"'{name}'" in out, name
    args = build_parser().parse_args(["bench", *SUITES, "--repeat", "2", "--json"])
    assert args.suites == list(SUITES) and args.repeat == 2 and args.json


@pytest.mark.parametrize(
    ("argv", "named"),
    [(["nope"], "'nope'"), (["core", "physics"], "'physics'"), (["--repeat", "0"], "--repeat")],
)
def test_bench_rejects_unknown_suites_with_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], named: str
) -> None:
    assert main(["bench", *argv]) == 2
    err = capsys.readouterr().err
    assert named in err and err.count("\n") == 1


def test_the_place_clock_counts_the_steps_of_open_loop_runs() -> None:
    """The trials' simulated time and physics time come from the world's step count and
    MuJoCo's step timer, so the arm's paths and the hand's segments (run inside
    mujoco.rollout, with no Python call per step) count as much as single steps."""
    import numpy as np

    from planner.arm import ArmIndex
    from scenarios.commands.place import _physics_clock
    from sim.world import World

    world = World.load()
    steps0, wall0 = _physics_clock(world)
    actuators = ArmIndex.of(world.model).actuators
    world.drive(actuators, world.data.ctrl[actuators] + np.linspace(0, 0.1, 40)[:, None])
    pos = world.data.mocap_pos[0] + np.zeros((25, 3))
    world.move_mocap(0, pos, np.tile([1.0, 0, 0, 0], (25, 1)))
    world.step(5)
    steps, wall = _physics_clock(world)
    assert steps - steps0 == 40 + 25 + 5
    assert wall > wall0
