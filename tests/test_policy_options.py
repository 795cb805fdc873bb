"""The options of ppbr.policies reach the decisions: R3's own off-model flag, the convention,
γ, and the belief carried from one round to the next."""

from __future__ import annotations

import math

import numpy as np
import pytest
from game_fixtures import state

from ppbr import levels
from ppbr.blocks import action_by_label, actions, build_game, parse_state
from ppbr.policies import ModelParams, PolicyError, make_human, make_robot


def test_ppbr_abstains_on_an_action_off_model_for_r3_but_not_for_r1() -> None:
    # Found by search over the 4-block library: at s = one with goals T and L-low, `up` is
    # H0-optimal (so R1 takes it as evidence) but H2-optimal for neither goal.
    goals = ("T", "L-low")
    up = action_by_label(state("one"), "up")
    game = build_game(goals, state("one"), [0.5, 0.5])
    h = game.human_index("up")
    assert not levels.off_model(game, "r1")[h] and levels.off_model(game, "r3")[h]
    rng = np.random.default_rng(0)
    ppbr = make_robot("ppbr", goals, [0.5, 0.5]).respond(state("one"), up, rng)
    assert ppbr.action is None and ppbr.off_model
    assert "off-model for R3" in ppbr.reason
    ioc = make_robot("ioc", goals, [0.5, 0.5]).respond(state("one"), up, rng)
    assert ioc.action is not None and not ioc.off_model
    # Told not to abstain, PPBR builds and still reports the flag.
    stubborn = make_robot("ppbr", goals, [0.5, 0.5], abstain_off_model=False)
    decision = stubborn.respond(state("one"), up, rng)
    assert decision.action is not None and decision.off_model


@pytest.mark.parametrize("convention", ["paper", "consistent"])
def test_the_convention_reaches_the_ppbr_robot_and_the_h2_human(convention: str) -> None:
    goals, prior, beta_h = ("T", "L"), [0.2, 0.8], 1.0
    side = action_by_label(state("up"), "side")
    game = build_game(goals, state("up"), prior)
    want = levels.r3_posterior(game, beta_h, 1.0, convention)[game.human_index("side")]
    other = "paper" if convention == "consistent" else "consistent"
    unwanted = levels.r3_posterior(game, beta_h, 1.0, other)[game.human_index("side")]
    assert abs(want[0] - unwanted[0]) > 1e-3  # the block-world case tells them apart
    robot = make_robot("ppbr", goals, prior, beta_h=beta_h, convention=convention)
    decision = robot.respond(state("up"), side, np.random.default_rng(0))
    assert [decision.r3_posterior[g] for g in goals] == pytest.approx(want, abs=1e-12)
    assert [decision.belief[g] for g in goals] == pytest.approx(want, abs=1e-12)
    human = make_human("h2", goals, "L", beta_h=beta_h, convention=convention)
    _, row = human.policy(state("up"), dict(zip(goals, prior, strict=True)))
    h2 = levels.h2_policy(game, beta_h, 1.0, convention)[game.goal_index("L")]
    assert row == pytest.approx(h2, abs=1e-12)
    assert abs(h2[0] - levels.h2_policy(game, beta_h, 1.0, other)[1, 0]) > 1e-3


@pytest.mark.parametrize("gamma", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("name", ["oracle", "ppbr"])
def test_gamma_discounts_the_robot_value(gamma: float, name: str) -> None:
    # At s = one under T, the human's `side` and the robot's best block are both correct
    # (+1 +1) and one round later the human places T's last block (+1, discounted once):
    # Q^O = 2 + γ. At b = 1/2, `side` is T's leverage action, so PPBR is sure of T too.
    side = action_by_label(state("one"), "side")
    robot = make_robot(name, ("T", "L"), [0.5, 0.5], true_goal="T", gamma=gamma)
    if name == "ppbr":
        robot = make_robot(name, ("T", "L"), [0.5, 0.5], gamma=gamma)
    decision = robot.respond(state("one"), side, np.random.default_rng(0))
    assert decision.belief == pytest.approx({"T": 1.0, "L": 0.0})
    assert decision.action is not None
    assert decision.value == pytest.approx(2.0 + gamma, abs=1e-12)


def test_an_invalid_gamma_is_refused_where_the_model_is_made() -> None:
    with pytest.raises(PolicyError, match="gamma"):
        make_human("h2", ("T", "L"), "T", gamma=1.5)
    with pytest.raises(PolicyError, match="gamma"):
        make_robot("ppbr", ("T", "L"), [0.5, 0.5], gamma=-0.1)
    with pytest.raises(PolicyError, match="gamma"):
        make_robot("ioc", ("T", "L"), [0.5, 0.5], gamma=math.nan)


def test_the_belief_is_carried_from_one_round_to_the_next() -> None:
    # Found by search over 5-block pairs: the human signals `up` at s = one and again at the
    # column of three; at β^H = 2 each signal moves the robot's belief.
    goals, true_goal = ("n5-1", "n5-2"), "n5-1"
    column = parse_state("0,0,0;0,0,1;0,0,2")
    rng = np.random.default_rng(0)
    robot = make_robot("ppbr", goals, [0.5, 0.5], beta_h=2.0)
    first = robot.respond(state("one"), action_by_label(state("one"), "up"), rng)
    assert robot.belief == first.belief
    assert 0.5 < first.belief[true_goal] < 1.0
    second = robot.respond(column, action_by_label(column, "up"), rng)
    assert first.belief[true_goal] < second.belief[true_goal] < 1.0
    assert math.isclose(sum(second.belief.values()), 1.0, rel_tol=1e-12)
    # The second update starts from the first posterior, not from the prior.
    fresh = make_robot("ppbr", goals, [0.5, 0.5], beta_h=2.0)
    from_prior = fresh.respond(column, action_by_label(column, "up"), rng)
    assert abs(from_prior.belief[true_goal] - second.belief[true_goal]) > 1e-2
    restarted = make_robot("ppbr", goals, first.belief, beta_h=2.0)
    again = restarted.respond(column, action_by_label(column, "up"), rng)
    assert again.belief == pytest.approx(second.belief, abs=1e-12)
    # Bayes by hand: b2 ∝ b1 · π^H2(up | column, b1; θ), from the level policies of the game
    # at the carried belief.
    game = build_game(goals, column, [first.belief[g] for g in goals])
    lik = levels.h2_policy(game, 2.0, 1.0)[:, game.human_index("up")]
    weights = np.array([first.belief[g] for g in goals]) * lik
    assert [second.belief[g] for g in goals] == pytest.approx(weights / weights.sum(), abs=1e-12)


def test_model_options_are_normalised_and_unknown_ones_refused() -> None:
    params = ModelParams(beta_h="inf", beta_r="2", gamma=1)  # type: ignore[arg-type]
    assert (params.beta_h, params.beta_r, params.gamma) == (math.inf, 2.0, 1.0)
    assert all(type(v) is float for v in (params.beta_h, params.beta_r, params.gamma))
    # A string β^R must still drive the robot (Algorithm 1 needs 0 < β^R < inf).
    robot = make_robot("ppbr", ("T", "L"), [0.2, 0.8], beta_r="1")
    up = state("up")
    decision = robot.respond(up, action_by_label(up, "side"), np.random.default_rng(0))
    assert "algorithm 1" in decision.reason
    with pytest.raises(PolicyError, match="no option"):
        make_robot("ioc", ("T", "L"), [0.5, 0.5], temperature=3)


def test_the_robots_name_their_model_in_the_reason() -> None:
    side = action_by_label(state("up"), "side")
    rng = np.random.default_rng(0)
    ioc = make_robot("ioc", ("T", "L"), [0.2, 0.8]).respond(state("up"), side, rng)
    assert ioc.reason == "R1 update on 'side'"
    finite = make_robot("ppbr", ("T", "L"), [0.2, 0.8], beta_h=2.0).respond(state("up"), side, rng)
    assert finite.reason == "R3 update on 'side'"


@pytest.mark.parametrize(
    ("field", "named"), [("beta_h", "^beta_h must"), ("beta_r", "^beta_r must")]
)
def test_model_param_errors_name_the_beta(field: str, named: str) -> None:
    with pytest.raises(ValueError, match=named):
        ModelParams(**{field: -1.0})


def test_the_robot_has_no_move_once_the_human_placed_the_last_block() -> None:
    # The bar of three plus a block on its middle is T (+1 under T); under L the new block
    # makes a column of two with a foot beside it (+1 too): Q^O = +1 whatever the belief.
    bar = parse_state("0,0,0;1,0,0;2,0,0")
    t_shape = parse_state("0,0,0;1,0,0;2,0,0;1,0,1")
    last = next(a for a in actions(bar) if a.successor == t_shape)
    decision = make_robot("ppbr", ("T", "L"), [0.5, 0.5], abstain_off_model=False).respond(
        bar, last, np.random.default_rng(0)
    )
    assert decision.action is None
    assert decision.reason.endswith("; goal size reached")
    assert decision.value == pytest.approx(1.0, abs=1e-12)
