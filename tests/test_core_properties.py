"""Property tests of the levels on random finite games (hypothesis)."""

from __future__ import annotations

import math
import os

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ppbr.analysis import leverage_map
from ppbr.game import AssistanceGame
from ppbr.levels import (
    h0_policy,
    h2_policy,
    h2_values,
    r1_policy,
    r1_posterior,
    r3_policy,
    r3_posterior,
)

BETAS = st.sampled_from([0.0, 0.05, 0.7, 3.0, 40.0, 1e6, math.inf])
CONVENTIONS = st.sampled_from(["paper", "consistent"])
VALUE = st.integers(-3, 3).map(float)  # integers: ties are exact and gaps are at least 1
# PPBR_HYPOTHESIS_EXAMPLES raises the example count for a deeper local search.
SETTINGS = settings(
    max_examples=int(os.environ.get("PPBR_HYPOTHESIS_EXAMPLES", "60")), deadline=None
)


@st.composite
def games(draw: st.DrawFn, ragged: bool = True) -> AssistanceGame:
    n_g = draw(st.integers(1, 4))
    n_h = draw(st.integers(1, 4))
    n_r = draw(st.integers(1, 4))
    sizes = [draw(st.integers(1, n_r)) if ragged else n_r for _ in range(n_h)]
    q_team = np.array([[[draw(VALUE) for _ in range(n_r)] for _ in range(n_h)] for _ in range(n_g)])
    for h, size in enumerate(sizes):
        q_team[:, h, size:] = -math.inf
    q_team = q_team[:, :, : max(sizes)]  # the last axis is as long as the longest row
    q_h0 = np.array([[draw(VALUE) for _ in range(n_h)] for _ in range(n_g)])
    weights = np.array([draw(st.integers(0, 5)) for _ in range(n_g)], dtype=float)
    assume(weights.sum() > 0)
    return AssistanceGame(
        goals=tuple(f"g{i}" for i in range(n_g)),
        human_actions=tuple(f"h{i}" for i in range(n_h)),
        robot_actions=tuple(tuple(f"r{i}" for i in range(s)) for s in sizes),
        q_team=q_team,
        q_h0=q_h0,
        prior=weights / weights.sum(),
    )


def assert_distribution_rows(array: np.ndarray, support: np.ndarray) -> None:
    assert np.all(np.isfinite(array)) and np.all(array >= 0)
    assert np.allclose(array.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    assert np.all(array[:, ~support] == 0.0) if support.ndim == 1 else np.all(array[~support] == 0)


EPS = float(np.finfo(float).eps)


@SETTINGS
@given(games(), BETAS, BETAS, CONVENTIONS)
def test_posteriors_and_policies_are_distributions(
    game: AssistanceGame, beta_h: float, beta_r: float, convention: str
) -> None:
    support = game.prior > 0
    assert_distribution_rows(r1_posterior(game, beta_h), support)
    assert_distribution_rows(r3_posterior(game, beta_h, beta_r, convention), support)
    assert_distribution_rows(r1_policy(game, beta_h, beta_r), game.feasible)
    assert_distribution_rows(r3_policy(game, beta_h, beta_r, convention, beta_r), game.feasible)
    everything = np.ones(game.n_human, dtype=bool)
    assert_distribution_rows(h0_policy(game, beta_h), everything)
    assert_distribution_rows(h2_policy(game, beta_h, beta_r, convention), everything)


@SETTINGS
@given(games(), BETAS, CONVENTIONS)
def test_beta_h_zero_gives_the_prior(game: AssistanceGame, beta_r: float, convention: str) -> None:
    prior = np.tile(game.prior, (game.n_human, 1))
    assert np.array_equal(r1_posterior(game, 0.0), prior)
    assert np.array_equal(r3_posterior(game, 0.0, beta_r, convention), prior)


def permuted(game: AssistanceGame, goals: list[int], human: list[int]) -> AssistanceGame:
    return AssistanceGame(
        goals=tuple(game.goals[i] for i in goals),
        human_actions=tuple(game.human_actions[i] for i in human),
        robot_actions=tuple(game.robot_actions[i] for i in human),
        q_team=game.q_team[goals][:, human],
        q_h0=game.q_h0[goals][:, human],
        prior=game.prior[goals],
    )


@SETTINGS
@given(games(), BETAS, BETAS, CONVENTIONS, st.randoms(use_true_random=False))
def test_relabelling_goals_and_human_actions_permutes_results(
    game: AssistanceGame, beta_h: float, beta_r: float, convention: str, rnd: object
) -> None:
    goals = list(range(game.n_goals))
    human = list(range(game.n_human))
    rnd.shuffle(goals)  # type: ignore[attr-defined]
    rnd.shuffle(human)  # type: ignore[attr-defined]
    other = permuted(game, goals, human)
    ix = np.ix_(human, goals)
    assert np.allclose(r1_posterior(other, beta_h), r1_posterior(game, beta_h)[ix], atol=1e-12)
    assert np.allclose(
        r3_posterior(other, beta_h, beta_r, convention),
        r3_posterior(game, beta_h, beta_r, convention)[ix],
        atol=1e-12,
    )
    assert np.allclose(
        h2_values(other, beta_h, beta_r, convention),
        h2_values(game, beta_h, beta_r, convention)[np.ix_(goals, human)],
        atol=1e-12,
    )
    assert np.allclose(
        r3_policy(other, beta_h, beta_r, convention),
        r3_policy(game, beta_h, beta_r, convention)[human],
        atol=1e-12,
    )
    if 0 < beta_r < math.inf:
        assert leverage_map(other, beta_r) == leverage_map(game, beta_r)


@SETTINGS
@given(games(ragged=False), BETAS, BETAS, CONVENTIONS, st.randoms(use_true_random=False))
def test_relabelling_robot_actions_permutes_policies_only(
    game: AssistanceGame, beta_h: float, beta_r: float, convention: str, rnd: object
) -> None:
    robot = list(range(game.n_robot_max))
    rnd.shuffle(robot)  # type: ignore[attr-defined]
    other = AssistanceGame(
        goals=game.goals,
        human_actions=game.human_actions,
        robot_actions=tuple(tuple(row[i] for i in robot) for row in game.robot_actions),
        q_team=game.q_team[:, :, robot],
        q_h0=game.q_h0,
        prior=game.prior,
    )
    assert np.allclose(
        r1_policy(other, beta_h, beta_r), r1_policy(game, beta_h, beta_r)[:, robot], atol=1e-12
    )
    assert np.allclose(
        r3_posterior(other, beta_h, beta_r, convention),
        r3_posterior(game, beta_h, beta_r, convention),
        atol=1e-12,
    )


@SETTINGS
@given(games())
def test_r1_finite_beta_h_converges_to_the_inf_path(game: AssistanceGame) -> None:
    limit = r1_posterior(game, math.inf)
    for beta_h in (1e3, 1e4, 1e5, 1e6):
        assert np.allclose(r1_posterior(game, beta_h), limit, rtol=0, atol=1e-9)


def min_gap(values: np.ndarray) -> float:
    """Smallest gap between a row's best value and a value below it by more than float noise.

    Gaps inside the inf path's argmax tolerance count too, as steps of the regrets do in
    `min_separation`: a finite β^H still resolves them (a Q^H2 of 3 beside 3 − 2.3e-10, from
    a robot's e^{-24} chance of its worse reply, gave an error of 2.5e-11 β^H).
    """
    best = values.max(axis=1, keepdims=True)
    finite = np.where(np.isfinite(values), np.abs(values), 0.0)
    noise = 64 * EPS * np.maximum(1.0, finite.max(axis=1, keepdims=True))
    gaps = best - values
    return float(np.where(gaps > noise, gaps, math.inf).min())


def min_separation(values: np.ndarray, prior: np.ndarray) -> float:
    """Smallest exponent that separates the finite-β^H R3 posterior from its limit.

    Two gaps set the rate e^{-β^H δ}: within a goal, best value minus a non-optimal value (the
    H2 policy's mass off the argmax set); across goals for one action, the difference of their
    regrets max Q − Q(a) (the likelihood ratio, which also decides off-model limits).
    """
    support = values[prior > 0]
    gaps = [min_gap(support)]
    regrets = support.max(axis=1, keepdims=True) - support
    for column in regrets.T:
        steps = np.diff(np.sort(column))
        # Steps above float noise count, even those inside the inf path's tie tolerance: a
        # finite β^H still resolves them, so such games converge too slowly to test here.
        steps = steps[steps > 64 * EPS * max(1.0, float(np.abs(column).max()))]
        if steps.size:
            gaps.append(float(steps.min()))
    return min(gaps)


def test_a_near_tie_the_inf_path_merges_is_no_separation() -> None:
    """A game Hypothesis found: the robot's reply to h0 is worse with chance ~e^{-24}, so
    Q^H2(g0, h0) = 3 − 2.3e-10 beside Q^H2(g0, h1) = 3. The inf path ties them; a finite β^H
    resolves them, and its R3 posterior leaves the limit like 2.5e-11 β^H: the convergence
    test must leave such games out (δ is that 2.3e-10 gap, not 1)."""
    game = AssistanceGame(
        goals=("g0", "g1"),
        human_actions=("h0", "h1", "h2"),
        robot_actions=(("r0", "r1"), ("r0",), ("r0",)),
        q_team=np.array(
            [
                [[3.0, -3.0], [3.0, -math.inf], [0.0, -math.inf]],
                [[0.0, 0.0], [1.0, -math.inf], [0.0, -math.inf]],
            ]
        ),
        q_h0=np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
        prior=np.array([0.5, 0.5]),
    )
    values = h2_values(game, math.inf, 4.0, "paper")
    assert 1e-10 < 3.0 - values[0, 0] < 1e-9
    assert min_separation(values, game.prior) < 1e-9
    limit = r3_posterior(game, math.inf, 4.0, "paper")
    errors = [np.abs(r3_posterior(game, b, 4.0, "paper") - limit).max() for b in (1e3, 1e5)]
    assert errors[1] > 50 * errors[0] > 0  # grows with β^H: no e^{-β^H δ} decay to test


@SETTINGS
@given(games(), st.sampled_from([0.3, 1.0, 4.0]), CONVENTIONS)
def test_r3_finite_beta_h_converges_to_the_inf_path(
    game: AssistanceGame, beta_r: float, convention: str
) -> None:
    # The error decays like e^{-β^H δ} down to a float floor: Q^H2 is an expectation whose
    # rounding (~ε·|Q|, a few operations deep) is multiplied by β^H inside the softmax.
    delta = min_separation(h2_values(game, math.inf, beta_r, convention), game.prior)
    assume(delta > 1e-2)
    limit = r3_posterior(game, math.inf, beta_r, convention)
    finite = np.abs(game.q_team[np.isfinite(game.q_team)])
    scale = max(1.0, float(finite.max()) if finite.size else 1.0)
    # The e^{-β^H δ} term enters once per action and goal, weighted by the prior's spread.
    support = game.prior[game.prior > 0]
    spread = game.prior.size * len(game.human_actions) * float(support.max() / support.min())
    for beta_h in (1e3, 1e4, 1e5, 1e6):
        error = np.abs(r3_posterior(game, beta_h, beta_r, convention) - limit).max()
        bound = spread * math.exp(-beta_h * delta) + 64 * beta_h * EPS * scale
        assert error <= bound, (beta_h, error, bound)


@SETTINGS
@given(games(), CONVENTIONS)
def test_no_nan_at_beta_one_million(game: AssistanceGame, convention: str) -> None:
    # RuntimeWarnings are errors under this project's pytest configuration.
    for array in (
        r1_posterior(game, 1e6),
        r1_policy(game, 1e6, 1e6),
        h2_policy(game, 1e6, 1e6, convention),
        r3_posterior(game, 1e6, 1e6, convention),
        r3_policy(game, 1e6, 1e6, convention, 1e6),
    ):
        assert not np.any(np.isnan(array))
