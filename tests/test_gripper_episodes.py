"""The robot's gripper in whole episodes: a corner cell only the vacuum cup can fill."""

from __future__ import annotations

import pytest

from scenarios import episode, scenario


@pytest.mark.slow
def test_flat_suction_scenario_needs_the_suction_cup() -> None:
    s = scenario.load("flat-suction").with_overrides(robot="ppbr")
    assert s.gripper == "suction"
    cup = episode.run_episode(s)
    assert cup.status == "ok", cup.error
    assert (cup.gripper, cup.built_goal, cup.success) == ("suction", "O-flat", True)
    assert all(st.placement_error_mm is not None and st.placement_error_mm < 2.0
               for st in cup.steps)
    jaws = episode.run_episode(s.with_overrides(gripper="jaws"))
    assert jaws.status == "fault" and jaws.error is not None
    assert jaws.error["type"] == "UnreachableTarget"
    assert "neighbours across both axes" in jaws.error["message"]
    last = jaws.steps[-1]
    # Decided, refused before any motion: the robot's cube never left its supply.
    assert (last.actor, last.intended_action, last.decision, last.block) == (
        "robot", cup.steps[-1].intended_action, "fault", None)
    assert [st.action for st in jaws.steps[:-1]] == [st.action for st in cup.steps[:-1]]


def test_human_motor_table_is_validated_before_any_work() -> None:
    from scenarios.scenario import ScenarioError, from_dict, load

    raw = {"name": "n", "goals": ["T", "L"], "true_goal": "T", "prior": [0.5, 0.5],
           "human": "h2", "robot": "ppbr"}
    assert from_dict({**raw, "human_motor": {"position_mm": 2, "yaw_deg": 1.5}}
                     ).human_motor.position_mm == 2.0
    for bad, field in (({"position_mm": -1}, "human_motor"), ({"sigma": 1}, "human_motor.sigma"),
                       ({"sloppy_p": 2}, "human_motor"), ("loud", "human_motor")):
        with pytest.raises(ScenarioError, match=f"field '{field}"):
            from_dict({**raw, "human_motor": bad})
    noisy = load("corrigibility").with_overrides(human_noise=(4.0, 2.0)).human_motor
    assert (noisy.position_mm, noisy.yaw_deg, noisy.sloppy_p) == (4.0, 2.0, 0.0)
    assert load("corrigibility").human_motor.is_zero


def test_human_noise_flag_parses_mm_and_degrees(capsys: pytest.CaptureFixture) -> None:
    from scenarios.cli import main
    from scenarios.parsing import CliError, parse_noise

    assert parse_noise("2") == (2.0, 2.0) and parse_noise("4,1.5") == (4.0, 1.5)
    for bad in ("", "x", "-1", "1,2,3", "inf", "nan"):
        with pytest.raises(CliError, match="--human-noise"):
            parse_noise(bad)
    assert main(["run", "corrigibility", "--human-noise", "-3"]) == 2
    assert "--human-noise" in capsys.readouterr().err


@pytest.mark.slow
def test_a_noisy_human_is_perceived_and_the_robot_places_beside_its_blocks() -> None:
    s = scenario.load("corrigibility").with_overrides(robot="ppbr", human_noise=(2.0, 2.0))
    noisy = episode.run_episode(s)
    assert noisy.status == "ok", noisy.error
    human_errors = [st.placement_error_mm for st in noisy.steps if st.actor == "human"]
    robot_errors = [st.placement_error_mm for st in noisy.steps if st.actor == "robot"]
    # The second human block lands millimetres off its lattice point (the first defines it).
    assert human_errors[1] is not None and human_errors[1] > 0.5
    assert all(e is not None and e < 1.0 for e in robot_errors)  # from their corrected targets
    assert noisy.built_goal == "T" and noisy.perceived_matches_intended
