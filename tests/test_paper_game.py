"""The running example at PartialUp: the paper's closed forms (sections 4.1-4.3)."""

from __future__ import annotations

import math

import pytest

from ppbr.analysis import advantage, ioc_ceiling
from ppbr.errors import GameError
from ppbr.levels import h2_values, r1_policy, r1_posterior, r3_posterior
from ppbr.paper_game import paper_game

PRIORS = [0.001, 0.01, 0.1, 0.2, 1 / 3, 0.4, 0.5, 0.7, 0.9, 0.999]
SIDE, UP, T, L = 0, 1, 0, 1


def kappa(b: float) -> float:
    """κ = 2(1 − 3b)/(1 + b) (section 4.3)."""
    return 2 * (1 - 3 * b) / (1 + b)


def test_matrices_are_the_papers() -> None:
    game = paper_game(0.3)
    assert game.goals == ("T", "L") and game.human_actions == ("side", "up")
    assert game.robot_actions == (("side", "up"), ("side", "up"))
    assert game.q_team[T].tolist() == [[2.0, 0.0], [0.0, -2.0]]
    assert game.q_team[L].tolist() == [[0.0, 2.0], [2.0, 0.0]]
    assert game.prior.tolist() == [0.3, 0.7]
    assert game.oracle_values().tolist() == [2.0, 2.0]


@pytest.mark.parametrize("bad", [-0.1, 1.5, math.nan])
def test_prior_out_of_range_is_rejected(bad: float) -> None:
    with pytest.raises(GameError):
        paper_game(bad)


@pytest.mark.parametrize("b", PRIORS)
def test_ioc_ceiling_is_2b_over_1_plus_b(b: float) -> None:
    ceiling = ioc_ceiling(paper_game(b))
    assert ceiling[SIDE, T] == pytest.approx(2 * b / (1 + b), rel=1e-12)
    assert ceiling[UP, T] == 0.0  # up is never H0-optimal for T


@pytest.mark.parametrize("b", PRIORS)
@pytest.mark.parametrize("beta_r", [0.1, 1.0, 5.0])
def test_x_and_y_closed_forms(b: float, beta_r: float) -> None:
    """x = (1 + e^{β^R κ})^{-1}, y = (1 + e^{2β^R})^{-1} at the β^H → ∞ R1 posterior."""
    policy = r1_policy(paper_game(b), math.inf, beta_r)
    x, y = policy[SIDE, SIDE], policy[UP, UP]
    assert x == pytest.approx(1 / (1 + math.exp(beta_r * kappa(b))), rel=1e-12)
    assert y == pytest.approx(1 / (1 + math.exp(2 * beta_r)), rel=1e-12)
    q = h2_values(paper_game(b), math.inf, beta_r)
    assert q[T].tolist() == pytest.approx([2 * x, -2 * y], rel=1e-12)
    assert q[L].tolist() == pytest.approx([2 * (1 - x), 2 * (1 - y)], rel=1e-12)
    a_t = advantage(paper_game(b), "side", "up", beta_r=beta_r)
    assert a_t[T] == pytest.approx(2 * (x + y), rel=1e-12)
    assert -a_t[L] == pytest.approx(2 * (x - y), rel=1e-12)


def test_x_converges_to_its_limit_as_beta_h_grows_under_the_consistent_convention() -> None:
    b, beta_r = 0.1, 1.0
    limit = 1 / (1 + math.exp(beta_r * kappa(b)))
    errors = [abs(r1_policy(paper_game(b), bh, beta_r)[SIDE, SIDE] - limit) for bh in (1, 3, 10)]
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-4


@pytest.mark.parametrize("b", [0.01, 0.1, 0.3])
def test_exponential_regime_rates(b: float) -> None:
    """x e^{β^R κ} → 1 and y e^{2β^R} → 1 as β^R → ∞, with error at most e^{−rate·β^R}."""
    k = kappa(b)
    for beta_r in (10.0, 30.0, 60.0):
        policy = r1_policy(paper_game(b), math.inf, beta_r)
        x, y = policy[SIDE, SIDE], policy[UP, UP]
        # 1e-14: the float floor of the products below.
        assert abs(x * math.exp(beta_r * k) - 1) <= 1.001 * math.exp(-beta_r * k) + 1e-14
        assert abs(y * math.exp(2 * beta_r) - 1) <= 1.001 * math.exp(-2 * beta_r) + 1e-14


@pytest.mark.parametrize(("b", "beta_r"), [(0.1, 8.0), (0.2, 8.0), (0.3, 40.0)])
def test_exponential_regime_advantages(b: float, beta_r: float) -> None:
    """A_T ≈ −A_L ≈ 2 e^{−β^R κ}, differing by the lower-order 4y (section 4.3).

    β^R is chosen so that both corrections, e^{−β^R κ} and e^{−β^R (2 − κ)}, are below 1%.
    """
    k = kappa(b)
    a = advantage(paper_game(b), "side", "up", beta_r=beta_r)
    scale = 2 * math.exp(-beta_r * k)
    assert a[T] / scale == pytest.approx(1.0, rel=1e-2)
    assert -a[L] / scale == pytest.approx(1.0, rel=1e-2)
    policy = r1_policy(paper_game(b), math.inf, beta_r)
    assert a[T] - (-a[L]) == pytest.approx(4 * policy[UP, UP], rel=1e-6)


@pytest.mark.parametrize("b", [0.01, 0.2, 0.6])
def test_hyperbolic_regime_first_order(b: float) -> None:
    """A_T = 2 − 2(1 − p)β^R + o(β^R), −A_L = 2pβ^R + o(β^R) as β^R → 0."""
    p = 2 * b / (1 + b)
    beta_r = 1e-5
    a = advantage(paper_game(b), "side", "up", beta_r=beta_r)
    assert (2 - a[T]) / beta_r == pytest.approx(2 * (1 - p), rel=1e-4)
    assert -a[L] / beta_r == pytest.approx(2 * p, rel=1e-4)


def test_r3_phase_boundary_at_prior_001() -> None:
    """Exponential regime: R3 is confident iff β^H ≫ e^{β^R κ}; hyperbolic: iff β^H ≫ 1/β^R."""
    game = paper_game(0.01)
    k = kappa(0.01)
    for beta_r in (3.0, 6.0):
        edge = math.exp(beta_r * k)
        assert r3_posterior(game, 1e3 * edge, beta_r)[SIDE, T] > 0.99
        assert r3_posterior(game, 1e-2 * edge, beta_r)[SIDE, T] < 0.5
    for beta_r in (1e-2, 1e-3):
        assert r3_posterior(game, 1e4 / beta_r, beta_r)[SIDE, T] > 0.99
        assert r3_posterior(game, 1e-2 / beta_r, beta_r)[SIDE, T] < 0.5


@pytest.mark.parametrize("b", PRIORS)
def test_r1_saturates_while_r3_approaches_one(b: float) -> None:
    game = paper_game(b)
    ceiling = 2 * b / (1 + b)
    r1 = [r1_posterior(game, bh)[SIDE, T] for bh in (1.0, 10.0, 1e3)]
    assert r1[0] < r1[1] < ceiling and r1[2] == pytest.approx(ceiling, rel=1e-12)
    r3 = [r3_posterior(game, bh, 1.0)[SIDE, T] for bh in (1e2, 1e4, 1e6)]
    assert r3[0] <= r3[1] <= r3[2] and r3[2] == pytest.approx(1.0, abs=1e-9)
    assert r3_posterior(game, math.inf, 1.0)[SIDE, T] == 1.0
    assert r3_posterior(game, math.inf, 1.0)[UP, L] == 1.0
