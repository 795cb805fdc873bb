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
