"""The H0-R1-H2-R3 levels: infeasible pairs, conventions, off-model actions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ppbr.game import AssistanceGame
from ppbr.levels import (
    h0_policy,
    h2_policy,
    h2_values,
    off_model,
    r1_policy,
    r1_posterior,
    r3_policy,
    r3_posterior,
)
from ppbr.paper_game import paper_game

NINF = -math.inf


def ragged_game() -> AssistanceGame:
    """Human action x has 3 robot follow-ups, y has 1, z has 2 with the middle one infeasible."""
    return AssistanceGame(
        goals=("a", "b"),
        human_actions=("x", "y", "z"),
        robot_actions=(("p", "q", "r"), ("p",), ("p", "q", "r")),
        q_team=[
            [[3.0, 1.0, 0.0], [1.0, NINF, NINF], [2.0, NINF, 0.0]],
            [[0.0, 1.0, 3.0], [2.0, NINF, NINF], [0.0, NINF, 2.0]],
        ],
        q_h0=[[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]],
        prior=[0.5, 0.5],
    )


@pytest.mark.parametrize("beta_r", [0.0, 0.5, 1e6, math.inf])
def test_r1_policy_puts_no_mass_on_infeasible_or_padded_pairs(beta_r: float) -> None:
    game = ragged_game()
    policy = r1_policy(game, 2.0, beta_r)
    assert np.all(policy[~game.feasible] == 0.0)
    assert np.allclose(policy.sum(axis=1), 1.0)
    assert policy[1, 0] == 1.0
    values = h2_values(game, 2.0, beta_r, "consistent")
    assert np.all(np.isfinite(values))


def test_r1_policy_is_the_softmax_of_the_posterior_expected_values() -> None:
    game = ragged_game()
    post = r1_posterior(game, 2.0)
    # Written out by hand for human action x: E[Q^O(x, ·)] under b^R1+(·|x).
    expected_values = post[0, 0] * np.array([3.0, 1.0, 0.0]) + post[0, 1] * np.array([0, 1, 3.0])
    weights = np.exp(0.7 * expected_values)
    assert np.allclose(r1_policy(game, 2.0, 0.7)[0], weights / weights.sum())
    # z: only p and r are feasible.
    ez = post[2, 0] * np.array([2.0, 0.0]) + post[2, 1] * np.array([0.0, 2.0])
    wz = np.exp(0.7 * ez)
    assert np.allclose(r1_policy(game, 2.0, 0.7)[2, [0, 2]], wz / wz.sum())


def test_h0_policy_limits() -> None:
    game = paper_game(0.3)
    assert h0_policy(game, math.inf).tolist() == [[1.0, 0.0], [0.5, 0.5]]
    assert h0_policy(game, 0.0).tolist() == [[0.5, 0.5], [0.5, 0.5]]
    e = math.exp(2.0)
    assert np.allclose(h0_policy(game, 1.0)[0], [e / (1 + e), 1 / (1 + e)])


def test_conventions_differ_at_finite_beta_h_and_agree_at_inf() -> None:
    game = paper_game(0.2)
    paper = h2_values(game, 1.0, 1.0, "paper")
    consistent = h2_values(game, 1.0, 1.0, "consistent")
    assert not np.allclose(paper, consistent)
    # "paper" does not depend on beta_h at all.
    assert np.allclose(paper, h2_values(game, 0.01, 1.0, "paper"))
    assert np.allclose(paper, h2_values(game, math.inf, 1.0, "consistent"))
    # ...and the consistent one converges to it as beta_h grows.
    assert np.allclose(h2_values(game, 1e3, 1.0, "consistent"), paper, atol=1e-12)


def test_reported_r1_posterior_does_not_depend_on_the_convention() -> None:
    game = paper_game(0.2)
    # R1 at beta_h = 1: Bayes with pi^H0 written out by hand.
    e = math.exp(2.0)
    lik_t = e / (1 + e)  # pi^H0(side | T)
    expected = 0.2 * lik_t / (0.2 * lik_t + 0.8 * 0.5)
    assert r1_posterior(game, 1.0)[0, 0] == pytest.approx(expected, rel=1e-12)
    a = r3_posterior(game, 1.0, 1.0, "paper")
    b = r3_posterior(game, 1.0, 1.0, "consistent")
    assert not np.allclose(a, b)  # the convention changes only R3, through Q^H2


def test_beta_zero_gives_the_prior_and_uniform_policies() -> None:
    game = ragged_game().with_prior([0.2, 0.8])
    assert np.allclose(r1_posterior(game, 0.0), [[0.2, 0.8]] * 3)
    assert np.allclose(r3_posterior(game, 0.0, 1.0, "consistent"), [[0.2, 0.8]] * 3)
    assert np.allclose(h2_policy(game, 0.0, 1.0), 1 / 3)
    assert np.allclose(r3_policy(game, 1.0, 1.0, beta_r3=0.0)[0], 1 / 3)


def off_model_game() -> AssistanceGame:
    """Action w is optimal for no goal: regret 2 under a, 1 under b, 1 under c."""
    return AssistanceGame(
        goals=("a", "b", "c"),
        human_actions=("x", "y", "w"),
        robot_actions=(("p",), ("p",), ("p",)),
        q_team=np.zeros((3, 3, 1)),
        q_h0=[[2.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        prior=[0.5, 0.3, 0.2],
    )


def test_off_model_action_gets_the_least_regret_limit_not_the_prior() -> None:
    game = off_model_game()
    assert off_model(game, "r1").tolist() == [False, False, True]
    limit = r1_posterior(game, math.inf)
    # Goals b and c tie on least regret 1; weights b(θ)/|A*(θ)| = 0.3/2 and 0.2/1.
    assert np.allclose(limit[2], [0.0, 0.15 / 0.35, 0.2 / 0.35])
    assert not np.allclose(limit[2], game.prior)
    # This is the limit of the finite update.
    assert np.allclose(r1_posterior(game, 1e3)[2], limit[2], atol=1e-12)
    assert np.allclose(r1_posterior(game, 1e6)[2], limit[2], atol=1e-12)
    # On-model actions follow Lemma 2.
    assert np.allclose(limit[0], [0.5 / 0.65, 0.15 / 0.65, 0.0])


def test_off_model_ignores_goals_outside_the_prior_support() -> None:
    game = off_model_game().with_prior([0.0, 0.0, 1.0])
    # x is optimal only for a, which has prior 0: off-model for this robot.
    assert off_model(game, "r1").tolist() == [True, False, True]
    assert r1_posterior(game, math.inf)[0].tolist() == [0.0, 0.0, 1.0]


def test_off_model_at_r3_uses_q_h2() -> None:
    game = paper_game(0.2)
    assert off_model(game, "r3", beta_r=1.0).tolist() == [False, False]
    with pytest.raises(ValueError, match="level"):
        off_model(game, "r2")


def test_no_warning_or_nan_at_beta_one_million() -> None:
    # pytest turns RuntimeWarning into an error, so this also checks for warnings.
    game = ragged_game()
    for convention in ("paper", "consistent"):
        for array in (
            r1_posterior(game, 1e6),
            r1_policy(game, 1e6, 1e6),
            h2_policy(game, 1e6, 1e6, convention),
            r3_posterior(game, 1e6, 1e6, convention),
            r3_policy(game, 1e6, 1e6, convention, 1e6),
        ):
            assert not np.any(np.isnan(array))
