"""Whole symbolic episodes and sweeps: the outcomes the paper predicts."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import pytest

from ppbr.blocks import goal, parse_state
from scenarios.sweeps.cells import cells
from scenarios.sweeps.grid import sweep
from scenarios.symbolic import prior_for, run_episode


@cache
def _up():  # built by a test, not at import
    return parse_state("up")




@pytest.mark.parametrize("b", [0.05, 0.2, 0.3])
def test_from_up_ioc_builds_l_and_ppbr_builds_t_below_a_third(b):
    prior = {"T": b, "L": 1 - b}
    ioc = run_episode(("T", "L"), "T", prior, "h2", "ioc", seed=1, start=_up())
    pp = run_episode(("T", "L"), "T", prior, "h2", "ppbr", seed=1, start=_up())
    assert ioc.built_goal == "L" and not ioc.success
    assert pp.built_goal == "T" and pp.success and pp.final_state == goal("T")
    assert [s.actor for s in pp.steps] == ["human", "robot"]
    assert pp.steps[1].r3_posterior["T"] == pytest.approx(1.0)
    assert ioc.steps[1].r1_posterior["T"] == pytest.approx(2 * b / (1 + b))


def test_episode_from_empty_alternates_and_is_reproducible():
    a = run_episode(("T", "L"), "T", [0.2, 0.8], "h2", "ppbr", seed=7)
    b = run_episode(("T", "L"), "T", [0.2, 0.8], "h2", "ppbr", seed=7)
    assert replace(a, wall_seconds=0.0) == replace(b, wall_seconds=0.0)
    assert a.steps and a.steps != run_episode(("T", "L"), "T", [0.2, 0.8], "h2", "ppbr",
                                              seed=7, robot_options={"prefer": ("side",)}).steps
    assert [s.actor for s in a.steps] == ["human", "robot", "human", "robot"]
    assert a.steps[0].action == "place"
    assert a.steps[1].r1_posterior == pytest.approx({"T": 0.2, "L": 0.8})  # uninformative
    assert len(a.final_state) == 4 and a.success
    for before, after in zip(a.steps, a.steps[1:], strict=False):
        assert after.state_before == before.state_after


def test_ppbr_succeeds_at_every_prior_with_a_pedagogic_human_and_ioc_fails_for_t():
    priors = [0.05, 0.15, 0.25, 0.45, 0.75, 0.95]
    rows = sweep(cells([("T", "L")], priors, ["h2"], ["ioc", "ppbr"], 12, seed=3))
    by = {(r["true_goal"], r["prior"], r["robot"]): r["success_rate"] for r in rows}
    for p in priors:
        assert by[("T", p, "ppbr")] == 1.0 and by[("L", p, "ppbr")] == 1.0
    for p in (0.05, 0.15, 0.25):
        assert by[("T", p, "ioc")] < 0.9  # fails whenever the robot's first block went up
    for p in (0.45, 0.75, 0.95):
        assert by[("T", p, "ioc")] == 1.0


def test_cross_play_literal_human_from_up():
    rows = sweep(cells([("T", "L")], [0.2], ["h0", "h2"], ["ioc", "ppbr"], 40, seed=0, start=_up()))
    by = {(r["true_goal"], r["human"], r["robot"]): r["success_rate"] for r in rows}
    assert by[("L", "h2", "ppbr")] == 1.0
    # a literal L-human places `side` half the time; PPBR reads it as T
    assert 0.25 < by[("L", "h0", "ppbr")] < 0.75
    assert by[("L", "h0", "ioc")] == 1.0  # IOC keeps L (ceiling below 1/2)
    assert by[("T", "h0", "ioc")] == 0.0 and by[("T", "h0", "ppbr")] == 1.0


def test_noisy_human_can_make_the_robot_abstain_and_the_episode_still_ends():
    abstained = 0
    for seed in range(30):
        result = run_episode(
            ("T", "L"),
            "T",
            [0.5, 0.5],
            "noisy",
            "ppbr",
            seed=seed,
            human_options={"epsilon": 0.5},
        )
        assert len(result.final_state) == 4
        abstained += result.abstentions
        for step in result.steps:
            if step.actor == "robot" and step.action is None:
                assert step.off_model and "off-model" in step.reason
    assert abstained > 0


def test_odd_goal_size_episode_ends_on_the_human_block():
    result = run_episode(("I3-lying", "V-upright"), "V-upright", [0.5, 0.5], "h2", "ppbr", seed=0)
    assert [s.actor for s in result.steps] == ["human", "robot", "human"]
    assert result.success


def test_prior_for_splits_the_rest_equally():
    assert prior_for(("T", "L", "L-low"), 0.4) == {"T": 0.4, "L": 0.3, "L-low": 0.3}
    with pytest.raises(ValueError, match="1.5"):
        prior_for(("T", "L"), 1.5)


def test_finite_beta_pedagogic_human_still_teaches_ppbr_from_up():
    wins = sum(
        run_episode(("T", "L"), "T", [0.2, 0.8], "h2", "ppbr", seed=s, start=_up(),
                    beta_h=5.0).success
        for s in range(40)
    )
    ioc = sum(
        run_episode(("T", "L"), "T", [0.2, 0.8], "h2", "ioc", seed=s, start=_up(),
                    beta_h=5.0).success
        for s in range(40)
    )
    assert wins >= 36 and ioc <= 4


def test_robot_prefer_reaches_the_papers_partial_up_from_the_empty_table():
    priors = [0.05, 0.25, 0.3, 0.45, 0.95]
    prefer = {"prefer": ("up",)}
    rows = sweep(cells([("T", "L")], priors, ["h2"], ["ioc", "ppbr"], 6, robot_options=prefer))
    by = {(r["true_goal"], r["prior"], r["robot"]): r["success_rate"] for r in rows}
    assert [by[("T", p, "ioc")] for p in priors] == [0.0, 0.0, 0.0, 1.0, 1.0]
    assert all(by[(g, p, "ppbr")] == 1.0 for g in ("T", "L") for p in priors)
    result = run_episode(("T", "L"), "T", [0.2, 0.8], "h2", "ioc", seed=4, robot_options=prefer)
    assert [s.action for s in result.steps[:2]] == ["place", "up"]
    assert result.steps[1].state_after == _up() and result.built_goal == "L"
