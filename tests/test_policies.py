"""Human and robot models: the contract of docs/ARCHITECTURE.md "Policies"."""

from __future__ import annotations

import math

import numpy as np
import pytest
from game_fixtures import state

from ppbr.blocks import Action, actions, parse_state
from ppbr.policies import PolicyError, RobotDecision, make_human, make_robot

GOALS = ("T", "L")


def _action(state, label) -> Action:
    return next(a for a in actions(state) if a.label == label)


@pytest.mark.parametrize("b", [0.05, 0.2, 0.32, 0.6])
def test_pedagogic_human_signals_and_only_ppbr_reads_the_signal_below_a_third(b):
    rng = np.random.default_rng(1)
    human = make_human("h2", GOALS, "T")
    assert human.act(state("up"), {"T": b, "L": 1 - b}, rng).label == "side"
    assert make_human("h2", GOALS, "L").act(state("up"), {"T": b, "L": 1 - b}, rng).label == "up"
    side = _action(state("up"), "side")
    ioc = make_robot("ioc", GOALS, [b, 1 - b]).respond(state("up"), side, rng)
    pp = make_robot("ppbr", GOALS, [b, 1 - b]).respond(state("up"), side, rng)
    assert ioc.r1_posterior["T"] == pytest.approx(2 * b / (1 + b))
    assert pp.r3_posterior["T"] == pytest.approx(1.0)
    # Both robots report both posteriors (not one table read twice: each is its closed form).
    assert ioc.r3_posterior == pytest.approx({"T": 1.0, "L": 0.0})
    assert pp.r1_posterior["T"] == pytest.approx(2 * b / (1 + b))
    assert pp.belief["T"] == pytest.approx(1.0)
    assert pp.action is not None and pp.action.successor == parse_state("0,0,0;1,0,0;2,0,0;1,0,1")
    ioc_builds_t = ioc.action.successor == parse_state("0,0,0;1,0,0;2,0,0;1,0,1")
    assert ioc_builds_t == (2 * b / (1 + b) > 0.5)
    assert "algorithm 1" in pp.reason


def test_oracle_and_prior_only():
    rng = np.random.default_rng(0)
    side = _action(state("up"), "side")
    oracle = make_robot("oracle", GOALS, [0.1, 0.9], true_goal="T").respond(state("up"), side, rng)
    assert oracle.belief == {"T": 1.0, "L": 0.0}
    assert oracle.action.successor == parse_state("0,0,0;1,0,0;2,0,0;1,0,1")
    prior_only = make_robot("prior-only", GOALS, [0.1, 0.9])
    decision = prior_only.respond(state("up"), side, rng)
    assert decision.belief == {"T": 0.1, "L": 0.9}
    assert decision.action.successor == parse_state("0,0,0;0,0,1;0,0,2;1,0,0")  # builds L
    assert decision.r1_posterior["T"] == pytest.approx(0.2 / 1.1)


def test_off_model_human_action_makes_the_robot_abstain_with_a_reason():
    rng = np.random.default_rng(0)
    corner = _action(state("side"), "side@corner")  # optimal for neither T nor L
    for name in ("ioc", "ppbr"):
        decision = make_robot(name, GOALS, [0.5, 0.5]).respond(state("side"), corner, rng)
        assert isinstance(decision, RobotDecision)
        assert decision.action is None and decision.off_model
        assert "off-model" in decision.reason and "side@corner" in decision.reason
        assert math.isclose(sum(decision.r1_posterior.values()), 1.0)
        assert math.isclose(sum(decision.r3_posterior.values()), 1.0)
    stubborn = make_robot("ppbr", GOALS, [0.5, 0.5], abstain_off_model=False)
    assert stubborn.respond(state("side"), corner, rng).action is not None


def test_illegal_human_action_is_reported_not_raised():
    rng = np.random.default_rng(0)
    far = Action("teleport", parse_state("0,0,0;0,0,1;0,0,2;0,0,3"))
    decision = make_robot("ppbr", GOALS, [0.5, 0.5]).respond(state("up"), far, rng)
    assert decision.action is None and decision.reason == "not a legal placement"


def test_literal_human_is_indifferent_where_h0_is():
    counts = {"side": 0, "up": 0}
    rng = np.random.default_rng(3)
    human = make_human("h0", GOALS, "L")
    for _ in range(400):
        counts[human.act(state("up"), {"T": 0.2, "L": 0.8}, rng).label] += 1
    assert 150 < counts["side"] < 250  # uniform over {side, up}, both H0-optimal for L


def test_noisy_and_scripted_humans():
    rng = np.random.default_rng(5)
    noisy = make_human("noisy", GOALS, "T", epsilon=1.0)
    labels = {noisy.act(state("side"), {"T": 0.5, "L": 0.5}, rng).label for _ in range(60)}
    assert labels == {"side@corner", "side@inline", "up"}
    clean = make_human("noisy", GOALS, "T", epsilon=0.0)
    assert {clean.act(state("up"), {"T": 0.5, "L": 0.5}, rng).label for _ in range(20)} == {"side"}
    script = make_human("scripted", GOALS, "T", script=["place", "up"])
    assert script.act((), {}, rng).label == "place"
    assert script.act(parse_state("one"), {}, rng).label == "up"
    with pytest.raises(PolicyError, match="no action for turn 2"):
        script.act(state("up"), {}, rng)
    bad = make_human("scripted", GOALS, "T", script=["jump"])
    with pytest.raises(PolicyError, match="'jump' is not available"):
        bad.act(state("up"), {}, rng)


def test_finite_beta_robot_uses_the_r3_response():
    rng = np.random.default_rng(0)
    side = _action(state("up"), "side")
    decision = make_robot("ppbr", GOALS, [0.2, 0.8], beta_h=2.0).respond(state("up"), side, rng)
    assert 0.2 < decision.r3_posterior["T"] < 1.0
    assert decision.r1_posterior["T"] < 2 * 0.2 / 1.2 + 1e-12


def test_bad_names_and_options_are_errors_that_name_them():
    with pytest.raises(PolicyError, match="unknown human model 'h9'"):
        make_human("h9", GOALS, "T")
    with pytest.raises(PolicyError, match="unknown robot model 'r9'"):
        make_robot("r9", GOALS, [0.5, 0.5])
    with pytest.raises(PolicyError, match="true goal 'O-flat'"):
        make_human("h2", GOALS, "O-flat")
    with pytest.raises(PolicyError, match="needs true_goal"):
        make_robot("oracle", GOALS, [0.5, 0.5])
    with pytest.raises(PolicyError, match="not a distribution"):
        make_robot("ioc", GOALS, [0.5, 0.6])
    with pytest.raises(PolicyError, match="no option"):
        make_human("h2", GOALS, "T", temperature=3)


def test_finite_beta_ppbr_robot_carries_its_own_r3_posterior():
    # Algorithm 1 is the β^H → ∞ limit: a robot told β^H = 2 must act on the β^H = 2 posterior.
    rng = np.random.default_rng(0)
    side = _action(state("up"), "side")
    decision = make_robot("ppbr", GOALS, [0.2, 0.8], beta_h=2.0).respond(state("up"), side, rng)
    assert decision.belief == pytest.approx(decision.r3_posterior)
    assert decision.belief["T"] < 0.9
    assert "algorithm 1" not in decision.reason


@pytest.mark.parametrize("beta_r", [0.0, math.inf])
def test_ppbr_robot_outside_algorithm_1_beta_r_uses_the_r3_response(beta_r):
    # Algorithm 1 takes a finite β^R > 0; any other β^R in [0, inf] is the plain R3 response.
    rng = np.random.default_rng(0)
    side = _action(state("up"), "side")
    decision = make_robot("ppbr", GOALS, [0.2, 0.8], beta_r=beta_r).respond(state("up"), side, rng)
    assert decision.belief == pytest.approx(decision.r3_posterior)
    assert decision.action is not None


def _first_robot_block(prefer, seed):
    robot = make_robot("ioc", GOALS, [0.2, 0.8], prefer=prefer)
    place = _action((), "place")
    return robot.respond((), place, np.random.default_rng(seed)).action.label


def test_prefer_breaks_the_uninformative_first_tie():
    # After the anchor, `side` and `up` have the same expected value under both goals.
    assert {_first_robot_block((), s) for s in range(20)} == {"side", "up"}
    assert {_first_robot_block(("up",), s) for s in range(20)} == {"up"}
    assert {_first_robot_block(("up@end", "side", "up"), s) for s in range(20)} == {"side"}


def test_prefer_never_overrides_a_strictly_better_action():
    rng = np.random.default_rng(0)
    side = _action(state("up"), "side")
    t_shape = parse_state("0,0,0;1,0,0;2,0,0;1,0,1")
    others = [a.label for a in actions(side.successor) if a.successor != t_shape]
    assert len(others) >= 2
    robot = make_robot("ppbr", GOALS, [0.2, 0.8], prefer=others)
    assert robot.respond(state("up"), side, rng).action.successor == t_shape
    with pytest.raises(PolicyError, match="prefer must be a sequence of action labels"):
        make_robot("ioc", GOALS, [0.5, 0.5], prefer="up")
