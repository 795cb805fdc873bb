"""Scenario files: the shipped ones load, and bad ones fail naming the field."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from scenarios import scenario, scenario_fields
from scenarios.scenario import Anchor, ScenarioError
from sim.layout import WORKSPACE

KNOWN = ("T", "L", "S", "O")


def _valid() -> dict[str, Any]:
    return {
        "name": "t",
        "goals": ["T", "L"],
        "true_goal": "T",
        "prior": {"T": 0.2, "L": 0.8},
        "human": "h2",
        "robot": "ppbr",
        "anchor": {"x": 0.5, "y": 0.0, "yaw_deg": 10.0},
        "seed": 3,
    }


def _load(raw: dict[str, Any]) -> scenario.Scenario:
    return scenario.from_dict(raw, source="x.toml", known_goals=KNOWN)


def test_valid_dict_round_trips_fields() -> None:
    s = _load(_valid())
    assert s.goals == ("T", "L")
    assert s.prior_dict() == {"T": 0.2, "L": 0.8}
    assert s.beta_h == math.inf and s.beta_r == 1.0 and s.convention == "paper"
    assert s.anchor == Anchor(0.5, 0.0, 10.0)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"goals": ["T", "Q"]}, "goals"),
        ({"goals": ["T"]}, "goals"),
        ({"goals": ["T", "T"]}, "goals"),
        ({"true_goal": "S"}, "true_goal"),
        ({"prior": {"T": 0.3, "L": 0.8}}, "prior"),
        ({"prior": {"T": -0.2, "L": 1.2}}, "prior"),
        ({"prior": {"T": 1.0}}, "prior"),
        ({"prior": [0.5]}, "prior"),
        ({"beta_h": -1.0}, "beta_h"),
        ({"beta_r": "fast"}, "beta_r"),
        ({"convention": "other"}, "convention"),
        ({"human": "h3"}, "human"),
        ({"robot": "r9"}, "robot"),
        ({"anchor": {"x": 2.0, "y": 0.0}}, "anchor.x"),
        ({"anchor": {"x": 0.5, "y": 0.9}}, "anchor.y"),
        ({"anchor": "somewhere"}, "anchor"),
        ({"seed": -1}, "seed"),
        ({"gamma": 1.5}, "gamma"),
        ({"colour": "red"}, "colour"),
    ],
)
def test_bad_field_is_named(change: dict[str, Any], field: str) -> None:
    raw = _valid() | change
    with pytest.raises(ScenarioError, match=f"'{field}'"):
        _load(raw)


def test_missing_field_is_named() -> None:
    raw = _valid()
    del raw["true_goal"]
    with pytest.raises(ScenarioError, match="'true_goal'"):
        _load(raw)


def test_goals_of_different_sizes_are_refused() -> None:
    sizes = {"T": 4, "L": 4, "S": 5}
    raw = _valid() | {"goals": ["T", "L", "S"], "prior": [0.2, 0.4, 0.4]}
    with pytest.raises(ScenarioError, match="same number of blocks"):
        scenario.from_dict(raw, known_goals=KNOWN, goal_sizes=sizes.__getitem__)


def test_random_anchor_is_seeded_and_inside_workspace() -> None:
    raw = _valid() | {"anchor": "random"}
    a1 = _load(raw).anchor_pose()
    a2 = _load(raw).anchor_pose()
    a3 = _load(raw | {"seed": 4}).anchor_pose()
    assert a1 == a2 and a1 != a3
    for a in (a1, a3):
        assert WORKSPACE.x[0] <= a.x <= WORKSPACE.x[1]
        assert WORKSPACE.y[0] <= a.y <= WORKSPACE.y[1]


def test_overrides_validate_and_renormalise() -> None:
    s = _load(_valid() | {"goals": ["T", "L", "S"], "prior": [0.2, 0.2, 0.6]})
    o = s.with_overrides(prior=0.5, robot="ioc", seed=9)
    assert o.robot == "ioc" and o.seed == 9
    assert o.prior == pytest.approx((0.5, 0.125, 0.375))
    with pytest.raises(ScenarioError, match="robot"):
        s.with_overrides(robot="nope")
    with pytest.raises(ScenarioError, match="prior"):
        s.with_overrides(prior=1.5)


def test_bad_toml_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("name = \n")
    with pytest.raises(ScenarioError, match="broken.toml"):
        scenario.load(str(path), known_goals=KNOWN)


def test_unknown_scenario_name_lists_shipped() -> None:
    with pytest.raises(ScenarioError, match="corrigibility"):
        scenario.scenario_path("no-such-scenario")


@pytest.mark.parametrize("name", ["corrigibility", "literal-human"])
def test_shipped_scenarios_load_against_the_library(name: str) -> None:
    s = scenario.load(name)
    assert s.name == name
    assert set(s.goals) >= {"T", "L"}


def test_shipped_scenarios_include_a_larger_goal_set() -> None:
    sizes = [len(scenario.load(n).goals) for n in scenario.shipped_names()]
    assert max(sizes) > 2


def test_corrigibility_is_the_papers_case() -> None:
    s = scenario.load("corrigibility")
    assert s.prior_dict() == {"T": 0.2, "L": 0.8}
    assert (s.true_goal, s.human, s.beta_h, s.convention) == ("T", "h2", math.inf, "paper")


def test_library_validation_names_unknown_goal_and_mixed_sizes() -> None:
    raw = _valid()
    with pytest.raises(ScenarioError, match="unknown goal 'Q'"):
        scenario.from_dict(raw | {"goals": ["T", "Q"]})
    with pytest.raises(ScenarioError, match="same number of blocks"):
        scenario.from_dict(raw | {"goals": ["T", "I3-lying"]})


def test_robots_list_defaults_to_the_robot_and_is_validated() -> None:
    assert _load(_valid()).run_robots() == ("ppbr",)
    assert _load(_valid() | {"robots": ["ioc", "ppbr"]}).run_robots() == ("ioc", "ppbr")
    with pytest.raises(ScenarioError, match="'robots'"):
        _load(_valid() | {"robots": ["ioc", "r2d2"]})
    assert scenario.load("corrigibility").run_robots() == ("ioc", "ppbr")


@pytest.mark.parametrize(
    ("name", "built"),
    [
        ("corrigibility", {"ioc": "L", "ppbr": "T"}),
        ("literal-human", {"ioc": "L", "ppbr": "T"}),
        ("four-goals", {"ioc": "L", "ppbr": "T"}),
    ],
)
def test_shipped_scenarios_do_what_their_comments_say(name: str, built: dict[str, str]) -> None:
    from scenarios.symbolic import run_episode

    s = scenario.load(name)
    assert s.run_robots() == tuple(built)
    for robot, goal in built.items():
        result = run_episode(
            s.goals, s.true_goal, s.prior_dict(), s.human, robot, seed=s.seed,
            robot_options=dict(s.robot_options), beta_h=s.beta_h, beta_r=s.beta_r,
            convention=s.convention, gamma=s.gamma,
        )
        assert [st.action for st in result.steps][:3] == ["place", "up", "side"]
        assert result.built_goal == goal, robot


# ------------------------------------------------------------------ issue 9: checked at load


def _library(**changes: Any) -> scenario.Scenario:
    raw = {k: v for k, v in (_valid() | changes).items() if v is not None}
    return scenario.from_dict(raw, source="x.toml")


@pytest.mark.parametrize("name", ["/abs/path", "../../x", "a/b", "x\0y", "..", ".h", "a" * 65,
                                  "sp ace", "a\\b"])
def test_name_is_a_plain_name(name: str) -> None:
    with pytest.raises(ScenarioError, match="field 'name'"):
        _library(name=name)


@pytest.mark.parametrize("name", ["corrigibility", "four-goals", "run_2", "v1.2", "A"])
def test_plain_names_pass(name: str) -> None:
    assert _library(name=name).name == name


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"human": "scripted"}, "human_options.script"),
        ({"human_options": {"epsilon": 0.1}}, "human_options.epsilon"),
        ({"human": "noisy", "human_options": {"epsilon": True}}, "human_options.epsilon"),
        ({"human": "scripted", "human_options": {"script": "side"}}, "human_options.script"),
        ({"human": "scripted", "human_options": {"script": ["place", "fly"]}},
         "human_options.script"),
        *[({"human_options": {k: 1.0}}, f"human_options.{k}") for k in
          ("beta_h", "beta_r", "convention", "gamma")],
        *[({"robot_options": {k: 1.0}}, f"robot_options.{k}") for k in
          ("beta_h", "beta_r", "convention", "gamma")],
        ({"robot_options": {"prefer": ["upp"]}}, "robot_options.prefer"),
        ({"robot_options": {"prefer": [1]}}, "robot_options.prefer"),
        ({"robot_options": {"abstain_off_model": 1}}, "robot_options.abstain_off_model"),
        ({"robot_options": {"true_goal": "T"}}, "robot_options.true_goal"),
        ({"robot": "oracle", "robot_options": {"true_goal": "Q"}}, "robot_options"),
        ({"beta_h": 1e300}, "beta_h"),
    ],
)
def test_options_are_checked_at_load(changes: dict[str, Any], field: str) -> None:
    with pytest.raises(ScenarioError, match=f"field '{field}"):
        _library(**changes)


def test_known_labels_and_scripts_pass() -> None:
    s = _library(human="scripted", human_options={"script": ["place", "side"]},
                 robot_options={"prefer": ["up", "side@inline"]})
    assert s.human_options["script"] == ["place", "side"]
    assert {"place", "up", "side", "side@inline", "up@end-z2"} <= scenario_fields.action_labels(4)


def test_file_errors_name_the_file(tmp_path: Path) -> None:
    (tmp_path / "dir.toml").mkdir()
    with pytest.raises(ScenarioError, match="is a folder"):
        scenario.load(str(tmp_path / "dir.toml"))
    (tmp_path / "latin.toml").write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    with pytest.raises(ScenarioError, match="latin.toml: not UTF-8 text"):
        scenario.load(str(tmp_path / "latin.toml"))
    with pytest.raises(ScenarioError, match="does not exist"):
        scenario.load(str(tmp_path / "none.toml"))
    with pytest.raises(ScenarioError, match="NUL"):
        scenario.load("a\0b")
