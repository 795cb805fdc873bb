"""Lemma 1/2, Definitions 1-4, Proposition 1 and Algorithm 1."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ppbr.analysis import (
    advantage,
    ioc_ceiling,
    leverage_map,
    ppbr,
    zero_cost_pedagogy,
)
from ppbr.errors import BetaError
from ppbr.game import AssistanceGame
from ppbr.levels import r3_policy, r3_posterior
from ppbr.paper_game import paper_game
from ppbr.random_game import random_game

GRID = [1e-6, *np.linspace(0.01, 0.99, 50).tolist(), 1 - 1e-6]


def lemma2(game: AssistanceGame, action: int) -> np.ndarray | None:
    """Eq. (ioc_ceiling_multi) written out directly; None if no goal in supp(b) has it optimal."""
    optimal = game.q_h0 == game.q_h0.max(axis=1, keepdims=True)  # exact: integer values
    weights = np.array(
        [
            game.prior[g] / optimal[g].sum() if optimal[g, action] else 0.0
            for g in range(game.n_goals)
        ]
    )
    return weights / weights.sum() if weights.sum() > 0 else None


def test_lemma2_on_random_games() -> None:
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(200):
        n_g, n_h, n_r = rng.integers(1, 6, size=3)
        game = random_game(rng, int(n_g), int(n_h), int(n_r), levels=2, sparse_prior=True)
        ceiling = ioc_ceiling(game)
        for a in range(game.n_human):
            expected = lemma2(game, a)
            if expected is not None:
                assert np.allclose(ceiling[a], expected, rtol=0, atol=1e-12)
                checked += 1
    assert checked > 300


@pytest.mark.parametrize(("k", "m"), [(1, 1), (1, 2), (2, 3), (1, 4)])
@pytest.mark.parametrize("b", [0.05, 0.5, 0.8])
def test_lemma1_two_goal_ceiling(k: int, m: int, b: float) -> None:
    """A*(θ*) ⊆ A*(θ'), sizes k ≤ m: the ceiling is m b / (m b + k (1 − b))."""
    n = 5
    q_h0 = np.zeros((2, n))
    q_h0[0, :k] = 1.0
    q_h0[1, :m] = 1.0
    game = AssistanceGame(
        goals=("star", "other"),
        human_actions=tuple(f"a{i}" for i in range(n)),
        robot_actions=(("r",),) * n,
        q_team=np.zeros((2, n, 1)),
        q_h0=q_h0,
        prior=[b, 1 - b],
    )
    assert ioc_ceiling(game)[0, 0] == pytest.approx(m * b / (m * b + k * (1 - b)), rel=1e-12)
    if k == m:  # Remark 1: identical optimal sets leave the prior unchanged
        assert ioc_ceiling(game)[0, 0] == pytest.approx(b, rel=1e-12)


def test_proposition1_on_random_games() -> None:
    """a ∈ L(θ) ⇒ b^R3+_∞(θ | a) = 1, and the finite β^H update approaches it."""
    rng = np.random.default_rng(7)
    exact = approached = 0
    for _ in range(150):
        n_g, n_h, n_r = rng.integers(2, 5, size=3)
        game = random_game(rng, int(n_g), int(n_h), int(n_r))
        leverage = leverage_map(game, beta_r=1.0)
        limit = r3_posterior(game, math.inf, 1.0)
        finite = r3_posterior(game, 1e6, 1.0)
        for g, goal in enumerate(game.goals):
            for action in leverage[goal]:
                a = game.human_index(action)
                assert limit[a, g] == 1.0
                exact += 1
                if game.prior[g] > 1e-3:
                    assert finite[a, g] > 1 - 1e-3
                    approached += 1
    assert exact > 100 and approached > 50


@pytest.mark.parametrize("beta_r", [0.1, 1.0, 5.0])
def test_paper_leverage_and_separability_for_every_prior(beta_r: float) -> None:
    for b in GRID:
        result = ppbr(paper_game(b), beta_r)
        assert result.leverage == {"T": frozenset({"side"}), "L": frozenset({"up"})}, b
        assert result.action_separable, b
        assert result.inverse_leverage() == {"side": "T", "up": "L"}
        assert result.h2_policy.tolist() == [[1.0, 0.0], [0.0, 1.0]]
        assert result.r3_posterior.tolist() == [[1.0, 0.0], [0.0, 1.0]]
        # R3 plays the oracle follow-up of L^{-1}(a^H): side after side (T), side after up (L).
        assert result.r3_policy.tolist() == [[1.0, 0.0], [1.0, 0.0]]


def test_r3_policy_attains_the_oracle_value_on_leveraging_actions() -> None:
    game = paper_game(0.1)
    result = ppbr(game, 1.0)
    for g, goal in enumerate(game.goals):
        for action in result.leverage[goal]:
            a = game.human_index(action)
            value = float(np.sum(result.r3_policy[a] * game.q_team[g, a]))
            assert value == game.oracle_values()[g] == 2.0


def test_advantages_at_level_zero_and_two() -> None:
    game = paper_game(0.2)
    assert advantage(game, "side", "up", level=0).tolist() == [2.0, 0.0]
    a2 = advantage(game, "side", "up", level=2, beta_r=1.0)
    assert a2[0] > 0 > a2[1]  # side is H2-better for T, worse for L
    with pytest.raises(ValueError, match="level"):
        advantage(game, "side", "up", level=1)


def test_zero_cost_pedagogy_checks_the_oracle_value() -> None:
    game = paper_game(0.5)
    good = {"T": frozenset({"side"}), "L": frozenset({"up"})}
    swapped = {"T": frozenset({"up"}), "L": frozenset({"side"})}
    assert zero_cost_pedagogy(game, good)
    assert not zero_cost_pedagogy(game, swapped)  # up under T reaches at most 0 < 2
    assert not zero_cost_pedagogy(game, {"T": frozenset({"side"}), "L": frozenset()})


def test_identical_goals_are_not_separable() -> None:
    game = AssistanceGame(
        goals=("A", "B"),
        human_actions=("x", "y"),
        robot_actions=(("p", "q"),) * 2,
        q_team=[[[2.0, 0.0], [0.0, 1.0]]] * 2,
        q_h0=[[1.0, 0.0]] * 2,
        prior=[0.5, 0.5],
    )
    result = ppbr(game, 1.0)
    assert not result.action_separable
    assert result.leverage == {"A": frozenset(), "B": frozenset()}
    assert result.r3_posterior.tolist() == [[0.5, 0.5], [0.5, 0.5]]


def test_costly_leverage_is_not_separable() -> None:
    """Disjoint H2-optimal sets, but B's signal z forgoes B's oracle value 3 (from y)."""
    game = AssistanceGame(
        goals=("A", "B"),
        human_actions=("x", "y", "z"),
        robot_actions=(("p", "q"),) * 3,
        q_team=[
            [[1.0, 1.0], [3.0, -10.0], [-1.0, -1.0]],
            [[-1.0, -1.0], [-10.0, 3.0], [1.0, 1.0]],
        ],
        q_h0=np.zeros((2, 3)),
        prior=[0.5, 0.5],
    )
    result = ppbr(game, 1.0)
    assert result.leverage == {"A": frozenset({"x"}), "B": frozenset({"z"})}
    assert not result.action_separable


@pytest.mark.parametrize("beta_r", [0.0, math.inf, -1.0])
def test_algorithm1_needs_a_finite_positive_beta_r(beta_r: float) -> None:
    with pytest.raises(BetaError):
        ppbr(paper_game(0.5), beta_r)


def test_algorithm1_agrees_with_the_levels_at_the_limit() -> None:
    # A consistency check of the two entry points (Algorithm 1 shares the levels' code);
    # the independent checks of what Algorithm 1 returns are in the next test.
    rng = np.random.default_rng(11)
    for _ in range(40):
        n_g, n_h, n_r = rng.integers(1, 5, size=3)
        game = random_game(rng, int(n_g), int(n_h), int(n_r), ragged=True, sparse_prior=True)
        result = ppbr(game, 2.0)
        assert np.array_equal(result.r3_posterior, r3_posterior(game, math.inf, 2.0))
        assert np.array_equal(result.r3_policy, r3_policy(game, math.inf, 2.0))
        assert result.leverage == leverage_map(game, 2.0)


def test_algorithm1_on_separable_random_games_identifies_the_goal() -> None:
    # Written from the definitions, not the levels: on a separable game each leveraging
    # action a of θ is H2-optimal for θ alone, so R3's posterior is the indicator of θ, and
    # R3 then plays oracle follow-ups of θ (zero cost: the oracle value V^O(θ) is reached).
    rng = np.random.default_rng(12)
    separable = 0
    for _ in range(150):
        n_g, n_h, n_r = (int(v) for v in rng.integers(2, 4, size=3))
        game = random_game(rng, n_g, n_h, n_r, ragged=True)
        result = ppbr(game, 2.0)
        if not result.action_separable:
            continue
        separable += 1
        values = result.h2_values
        for g, goal in enumerate(game.goals):
            assert result.leverage[goal], goal
            for action in result.leverage[goal]:
                a = game.human_index(action)
                # Optimal for θ, and for no other goal (the sets are disjoint).
                assert values[g, a] >= values[g].max() - 1e-9
                others = [k for k in range(n_g) if k != g]
                assert all(values[k, a] < values[k].max() - 1e-9 for k in others)
                assert result.r3_posterior[a].tolist() == [float(k == g) for k in range(n_g)]
                follow = game.q_team[g, a]
                support = result.r3_policy[a] > 0
                assert np.all(follow[support] == follow.max()), (goal, action)
                assert follow.max() == game.q_team[g].max()  # V^O(θ) on this action
    assert separable >= 20  # 38 of these 150 draws
