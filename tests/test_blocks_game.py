"""The paper's claims, derived from the block geometry (no hand-written matrices)."""

from __future__ import annotations

import numpy as np
import pytest

from ppbr.analysis import ioc_ceiling, ppbr
from ppbr.blocks import build_game, parse_state
from ppbr.levels import r1_posterior, r3_posterior
from ppbr.report import analysis_report

PRIORS = [0.01, 0.1, 0.2, 0.3, 1 / 3, 0.4, 0.5, 0.7, 0.9, 0.99]


@pytest.mark.parametrize("b", PRIORS)
def test_at_up_the_block_game_agrees_with_the_paper(b):
    game = build_game(["T", "L"], parse_state("up"), [b, 1 - b])
    assert game.human_actions == ("side", "up")
    ceiling = ioc_ceiling(game)
    side, up = game.human_index("side"), game.human_index("up")
    assert ceiling[side, 0] == pytest.approx(2 * b / (1 + b))
    assert ceiling[up, 0] == pytest.approx(0.0)
    result = ppbr(game, 1.0)
    assert result.action_separable
    assert result.leverage == {"T": frozenset({"side"}), "L": frozenset({"up"})}
    assert result.r3_posterior[side].tolist() == pytest.approx([1.0, 0.0])
    assert result.r3_posterior[up].tolist() == pytest.approx([0.0, 1.0])
    report = analysis_report(game)
    assert report["h0_optimal"] == {"T": ["side"], "L": ["side", "up"]}
    assert report["leverage"] == {"T": ["side"], "L": ["up"]}
    assert report["action_separable"] is True


@pytest.mark.parametrize("b", [0.1, 0.25, 0.5, 0.8])
def test_the_first_placement_is_uninformative(b):
    game = build_game(["T", "L"], parse_state("empty"), [b, 1 - b])
    assert game.human_actions == ("place",)
    assert game.robot_actions == (("side", "up"),)
    np.testing.assert_allclose(r1_posterior(game, np.inf)[0], [b, 1 - b])
    np.testing.assert_allclose(r3_posterior(game, np.inf, 1.0)[0], [b, 1 - b])
    np.testing.assert_allclose(r1_posterior(game, 3.0)[0], [b, 1 - b])
    # the robot's follow-ups have the same value under both goals: side and up tie
    assert np.all(game.q_team[:, 0, 0] == game.q_team[:, 0, 1])


def test_ioc_is_stuck_below_the_decision_boundary_when_the_prior_is_below_a_third():
    for b in (0.05, 0.2, 0.32):
        game = build_game(["T", "L"], parse_state("up"), [b, 1 - b])
        assert ioc_ceiling(game)[game.human_index("side"), 0] < 0.5
    game = build_game(["T", "L"], parse_state("up"), [0.34, 0.66])
    assert ioc_ceiling(game)[game.human_index("side"), 0] > 0.5


def test_at_side_the_inline_placement_is_t_only_and_up_signals_l():
    game = build_game(["T", "L"], parse_state("side"), [0.2, 0.8])
    report = analysis_report(game)
    assert report["h0_optimal"] == {"T": ["side@inline", "up"], "L": ["up"]}
    assert report["leverage"] == {"T": ["side@inline"], "L": ["up"]}
    assert report["off_model"]["side@corner"] is True


def test_at_one_the_robot_follow_ups_are_worth_the_same_under_both_goals():
    from ppbr.blocks import actions, goal, v_team

    follow = {a.label: a.successor for a in actions(parse_state("one"))}
    assert set(follow) == {"side", "up"}
    for name in ("T", "L"):
        assert v_team(follow["side"], goal(name)) == v_team(follow["up"], goal(name)) == 2
