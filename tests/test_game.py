"""AssistanceGame validation and the log-space helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from game_fixtures import make

from ppbr.errors import BetaError, ConventionError, GameError, LabelError
from ppbr.levels import h2_values, r1_posterior
from ppbr.logspace import argmax_mask, boltzmann_posterior, check_beta, off_model_mask, softmax
from ppbr.paper_game import paper_game


def test_valid_game_is_frozen_and_read_only() -> None:
    game = make()
    assert game.n_goals == 2 and game.n_human == 2 and game.n_robot_max == 2
    assert game.feasible.tolist() == [[True, True], [True, False]]
    with pytest.raises(ValueError):
        game.q_team[0, 0, 0] = 5.0
    with pytest.raises(AttributeError):
        game.goals = ("c", "d")  # type: ignore[misc]


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"prior": [0.5, 0.6]}, "^prior must sum to 1 within"),
        ({"prior": [1.2, -0.2]}, "^prior must be non-negative"),
        ({"prior": [0.5]}, "^prior has shape"),
        ({"q_h0": [[1.0, math.nan], [0.0, 1.0]]}, "^q_h0 must be finite"),
        (
            {"q_team": [[[math.nan, 0.0], [2.0, -math.inf]], [[0, 1], [0.5, -math.inf]]]},
            "^q_team contains NaN",
        ),
        (
            {"q_team": [[[math.inf, 0.0], [2.0, -math.inf]], [[0, 1], [0.5, -math.inf]]]},
            r"^q_team contains \+inf",
        ),
        (
            {"q_team": [[[1.0, 0.0], [2.0, 3.0]], [[0.0, 1.0], [0.5, 3.0]]]},
            "^q_team pads robot actions of human action 'y'",
        ),
        (
            {"q_team": [[[1.0, -math.inf], [2, -math.inf]], [[0, 1], [0.5, -math.inf]]]},
            "^q_team marks different pairs infeasible",
        ),
        ({"q_team": np.zeros((2, 2, 3))}, "^q_team has shape"),
        ({"q_h0": np.zeros((2, 3))}, "^q_h0 has shape"),
        ({"goals": ()}, "^goals is empty"),
        ({"goals": ("a", "a")}, "^goals has duplicate labels"),
        ({"human_actions": ()}, "^human_actions is empty"),
        ({"robot_actions": (("p", "q"), ())}, r"^robot_actions\['y'\] is empty"),
        ({"robot_actions": (("p", "q"),)}, "^robot_actions needs one label tuple per human action"),
        ({"q_h0": [["u", "v"], [0, 1]]}, "^q_h0 is not a numeric array"),
        ({"prior": ["u", "v"]}, "^prior is not a numeric array"),
        ({"q_team": "abc"}, "^q_team is not a numeric array"),
    ],
)
def test_invalid_games_raise_game_error(changes: dict[str, object], message: str) -> None:
    with pytest.raises(GameError, match=message):
        make(**changes)


def test_a_human_action_with_no_feasible_robot_action_is_rejected() -> None:
    inf = -math.inf
    with pytest.raises(GameError, match="no feasible robot action"):
        make(q_team=[[[1.0, 0.0], [inf, inf]], [[0.0, 1.0], [inf, inf]]])


def test_with_prior_revalidates() -> None:
    game = make()
    assert game.with_prior([1.0, 0.0]).prior.tolist() == [1.0, 0.0]
    assert game.prior.tolist() == [0.25, 0.75]  # the original is untouched
    with pytest.raises(GameError):
        game.with_prior([0.3, 0.3])


def test_labels_are_looked_up_with_clear_errors() -> None:
    game = make()
    assert game.human_index("y") == 1 and game.goal_index("b") == 1
    with pytest.raises(LabelError, match="'z'"):
        game.human_index("z")


@pytest.mark.parametrize("beta", [-1.0, math.nan, "fast", None])
def test_bad_betas_raise(beta: object) -> None:
    with pytest.raises(BetaError):
        check_beta(beta)  # type: ignore[arg-type]
    with pytest.raises(BetaError):
        r1_posterior(paper_game(0.5), beta)  # type: ignore[arg-type]


def test_unknown_convention_raises() -> None:
    with pytest.raises(ConventionError, match="'literal'"):
        h2_values(paper_game(0.5), 1.0, 1.0, "literal")


def test_softmax_ignores_infeasible_entries_on_every_path() -> None:
    values = np.array([[1.0, 2.0, -math.inf], [0.0, -math.inf, -math.inf]])
    for beta in (0.0, 1.0, 1e6, math.inf):
        policy = softmax(values, beta, axis=1)
        assert policy[0, 2] == 0.0 and policy[1].tolist() == [1.0, 0.0, 0.0]
        assert np.allclose(policy.sum(axis=1), 1.0)
    assert softmax(values, 0.0, axis=1)[0].tolist() == [0.5, 0.5, 0.0]
    assert softmax(values, math.inf, axis=1)[0].tolist() == [0.0, 1.0, 0.0]
    expected = np.exp([1.0, 2.0]) / np.exp([1.0, 2.0]).sum()
    assert np.allclose(softmax(values, 1.0, axis=1)[0, :2], expected)


def test_argmax_tolerance_is_relative_to_the_value_scale() -> None:
    # 1e-7 apart at scale 1e3 is a tie (tolerance 1e-6); 1e-7 apart at scale 1 is not.
    assert argmax_mask(np.array([1000.0, 1000.0 - 1e-7])).tolist() == [True, True]
    assert argmax_mask(np.array([1.0, 1.0 - 1e-7])).tolist() == [True, False]
    assert argmax_mask(np.array([1.0, 1.0 - 1e-10])).tolist() == [True, True]


def test_bayes_at_huge_beta_is_finite_and_matches_the_limit() -> None:
    prior = np.array([0.3, 0.7])
    values = np.array([[5.0, 0.0, 5.0], [1.0, 3.0, 2.0]])
    limit = boltzmann_posterior(prior, values, math.inf)
    for beta in (1e3, 1e6):
        finite = boltzmann_posterior(prior, values, beta)
        assert np.all(np.isfinite(finite))
        assert np.allclose(finite, limit, atol=1e-12)
    # a = 0: optimal only for goal 0 -> certain; a = 1: optimal only for goal 1.
    assert limit.tolist()[0] == [1.0, 0.0] and limit.tolist()[1] == [0.0, 1.0]


def test_bayes_keeps_full_precision_at_huge_beta() -> None:
    # Identical likelihood rows carry no information: the posterior is the prior to rounding,
    # even though each log-likelihood is about -1e6 (where float spacing is ~1e-10).
    prior = np.array([1 / 3, 2 / 3, 0.0])
    values = np.array([[0.0, 0.0, 1.0]] * 3)
    posterior = boltzmann_posterior(prior, values, 1e6)
    assert np.allclose(posterior, prior, rtol=0, atol=1e-15)


def test_goal_lookup_error_lists_the_goals() -> None:
    with pytest.raises(LabelError, match=r"^unknown goal 'z'; the game has \['a', 'b'\]$"):
        make().goal_index("z")


def test_argmax_tolerance_is_per_slice() -> None:
    # The large row must not widen the small row's tolerance (1e-9 · 1e6 = 1e-3 > 1e-4).
    mask = argmax_mask(np.array([[1e6, 0.0], [1.0, 1.0 - 1e-4]]), axis=1)
    assert mask.tolist() == [[True, False], [True, False]]


def test_bayes_returns_floats_for_an_integer_prior() -> None:
    posterior = boltzmann_posterior([0, 1], np.array([[1.0, 0.0], [0.0, 1.0]]), 0.0)
    assert posterior.dtype == np.float64 and posterior.tolist() == [[0.0, 1.0], [0.0, 1.0]]


def test_bayes_precision_at_huge_beta_ignores_goals_outside_the_support() -> None:
    # Action 0 is optimal only for goal 0, which has prior 0: the shift that keeps full
    # precision at β = 1e6 must come from the goals in the support (log-likelihood ~ -1e6).
    prior = np.array([0.0, 0.3, 0.7])
    values = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])
    posterior = boltzmann_posterior(prior, values, 1e6)
    assert np.allclose(posterior[0], prior, rtol=0, atol=1e-15)


def test_least_regret_ties_are_relative_to_the_value_scale() -> None:
    # Action 1 is optimal for neither goal; its regrets 1 and 1 + 1e-6 tie at value scale 1e4
    # (tolerance 1e-5), so the limit keeps both goals with their prior weights.
    values = np.array([[1e4, 1e4 - 1.0], [1e4, 1e4 - 1.0 - 1e-6]])
    limit = boltzmann_posterior(np.array([0.4, 0.6]), values, math.inf)
    assert limit[1].tolist() == pytest.approx([0.4, 0.6], abs=1e-15)


def test_a_custom_argmax_tolerance_reaches_every_step_of_the_limit() -> None:
    # With atol = 0.1 (scale 1), 0.99 ties with 1.0: A*(a) = {0, 1}, A*(b) = {0}.
    prior = np.array([0.5, 0.5])
    values = np.array([[1.0, 0.99, 0.5], [1.0, 0.0, 0.0]])
    limit = boltzmann_posterior(prior, values, math.inf, atol=0.1)
    assert limit[0].tolist() == pytest.approx([0.5 / 2 / (0.5 / 2 + 0.5), 0.5 / (0.5 / 2 + 0.5)])
    assert limit[1].tolist() == [1.0, 0.0]
    assert off_model_mask(prior, values, atol=0.1).tolist() == [False, False, True]
    assert off_model_mask(prior, values).tolist() == [False, True, True]
