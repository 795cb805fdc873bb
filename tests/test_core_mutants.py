"""Contracts of the PPBR core that the mutation run (issue 14) found untested.

Every expected value is derived by hand: the running example at PartialUp (ppbr/paper_game.py;
the closed forms of tests/test_paper_closed_forms.py, recomputed here with math.exp), small
games whose Q tables are written out below, the block world's placements counted by hand, or
the definitions (the prior's validation, Def. 3's tolerance, Bayes' rule).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from functools import cache

import numpy as np
import pytest

from ppbr.analysis import advantage, leverage_map, optimal_sets, ppbr, zero_cost_pedagogy
from ppbr.blocks import Action, Canonical, action_by_label, actions, build_game, parse_state
from ppbr.errors import BetaError, GameError
from ppbr.game import AssistanceGame
from ppbr.logspace import boltzmann_posterior, off_model_mask
from ppbr.paper_game import paper_game
from ppbr.policies import (
    LevelRobot,
    ModelParams,
    PolicyError,
    _as_dict,
    make_human,
    make_robot,
)
from ppbr.random_game import random_game
from ppbr.report import _by_action

GOALS = ("T", "L")
@cache
def _up() -> Canonical:  # a column of two: A(s) = (side, up); built by a test, not at import
    return parse_state("up")


@cache
def _side() -> Canonical:  # two blocks side by side; built by a test, not at import
    return parse_state("side")


@cache
def _bar() -> Canonical:  # three in a row, one block from T or L; built by a test
    return parse_state("0,0,0;1,0,0;2,0,0")




def sigma(z: float) -> float:
    return 1.0 / (1.0 + math.exp(-z))


def paper_xy(b: float, beta_h: float, beta_r: float, convention: str) -> tuple[float, float]:
    """x = π^R1(side | side), y = π^R1(up | up) in the running example (b = b(T)).

    R1 after side believes T with p = b σ(2β^H) / (b σ(2β^H) + (1 − b)/2) ("consistent"), or
    p(∞) = 2b / (1 + b) ("paper"). Its block `side` is then worth 2p, `up` 2(1 − p), so
    x = σ(β^R (4p − 2)); after up the gap is 2 whatever it believes: y = σ(−2β^R).
    """
    if convention == "paper":
        p = 2 * b / (1 + b)
    else:
        lik_t = sigma(2 * beta_h)
        p = b * lik_t / (b * lik_t + (1 - b) / 2)
    return sigma(beta_r * (4 * p - 2)), sigma(-2 * beta_r)


class Draws:
    """A RandomSource that returns the given numbers in turn (and counts the calls)."""

    def __init__(self, *values: float) -> None:
        self._values: Iterator[float] = iter(values)
        self.calls = 0

    def random(self) -> float:
        self.calls += 1
        return next(self._values)


# ------------------------------------------------------------------ ppbr.random_game


def _games(**options: object) -> list[AssistanceGame]:
    return [
        random_game(np.random.default_rng(seed), 3, 3, 3, **options)  # type: ignore[arg-type]
        for seed in range(30)
    ]


def test_random_game_values_are_the_integers_minus_levels_to_levels() -> None:
    for levels, games in ((3, _games()), (1, _games(levels=1))):
        team = {v for g in games for v in g.q_team.ravel().tolist()}
        h0 = {v for g in games for v in g.q_h0.ravel().tolist()}
        want = {float(v) for v in range(-levels, levels + 1)}
        # 30 games hold 810 team values and 270 H0 values: every level shows up.
        assert team == want and h0 == want


def test_random_game_rows_are_full_unless_ragged() -> None:
    for game in _games():
        assert all(len(row) == 3 for row in game.robot_actions)
        assert np.all(np.isfinite(game.q_team))
    ragged = _games(ragged=True)
    lengths = {len(row) for g in ragged for row in g.robot_actions}
    assert lengths == {1, 2, 3}
    for game in ragged:
        longest = max(len(row) for row in game.robot_actions)
        assert game.q_team.shape[2] == longest
        for h, row in enumerate(game.robot_actions):
            assert np.all(np.isfinite(game.q_team[:, h, : len(row)]))
            assert np.all(game.q_team[:, h, len(row) :] == -math.inf)


@pytest.mark.parametrize("n_goals", [2, 4])
def test_a_sparse_prior_zeroes_some_goals_but_never_all(n_goals: int) -> None:
    priors = [
        random_game(np.random.default_rng(seed), n_goals, 2, 2, sparse_prior=True).prior
        for seed in range(40)
    ]
    assert all(p.sum() == pytest.approx(1.0, abs=1e-12) and p.max() > 0 for p in priors)
    # Some priors lose goals, and (with four goals) some keep at least two.
    assert any(np.any(p == 0.0) for p in priors)
    if n_goals > 2:
        assert any(np.any(p == 0.0) and np.sum(p > 0) >= 2 for p in priors)
    dense = [random_game(np.random.default_rng(s), n_goals, 2, 2).prior for s in range(40)]
    assert all(np.all(p > 0) for p in dense)


def test_a_sparse_prior_over_one_goal_draws_nothing_more() -> None:
    # With one goal there is nothing to zero: the game and the generator's state are those of
    # the dense call (seeded callers draw the same numbers afterwards either way).
    sparse_rng, dense_rng = np.random.default_rng(7), np.random.default_rng(7)
    sparse = random_game(sparse_rng, 1, 2, 2, sparse_prior=True)
    dense = random_game(dense_rng, 1, 2, 2)
    assert sparse.prior.tolist() == [1.0]
    assert sparse.q_team.tolist() == dense.q_team.tolist()
    assert sparse_rng.random(4).tolist() == dense_rng.random(4).tolist()


class FixedUniform(np.random.Generator):
    """A Generator whose uniform draws all equal `value` (its other draws are PCG64's)."""

    value = 0.3

    def random(  # type: ignore[override]
        self, size: int | None = None, dtype: type = np.float64, out: np.ndarray | None = None
    ) -> np.ndarray:
        return np.full(() if size is None else size, self.value)


class JustBelow(FixedUniform):
    value = float(np.nextafter(0.3, 0.0))


def test_the_sparse_cut_drops_a_goal_below_0_3_and_keeps_it_at_0_3() -> None:
    # A goal is dropped when its uniform draw is < 0.3 (probability 0.3 each): at exactly
    # 0.3 all three keep their Dirichlet weight; one ulp below, all are dropped and a single
    # goal gets the whole prior back.
    kept = random_game(FixedUniform(np.random.PCG64(0)), 3, 2, 2, sparse_prior=True).prior
    dense = random_game(np.random.default_rng(0), 3, 2, 2).prior
    assert kept.tolist() == dense.tolist() and np.all(kept > 0)
    dropped = random_game(JustBelow(np.random.PCG64(0)), 3, 2, 2, sparse_prior=True).prior
    assert sorted(dropped.tolist()) == [0.0, 0.0, 1.0]


# ------------------------------------------------------------------ ppbr.paper_game, ppbr.game


@pytest.mark.parametrize("bad", [1.5, 2.0, -0.5])
def test_paper_game_names_the_prior_of_t(bad: float) -> None:
    with pytest.raises(GameError, match=rf"^prior of T must be in \[0, 1\], got {bad}$"):
        paper_game(bad)


@pytest.mark.parametrize("bad", [["a", "b"], [0.5 + 0j, 0.5]])
def test_with_prior_refuses_a_non_numeric_prior_like_a_new_game(bad: list[object]) -> None:
    with pytest.raises(GameError, match="^prior is not a numeric array"):
        paper_game(0.5).with_prior(bad)  # type: ignore[arg-type]
    assert paper_game(0.5).with_prior([0.25, 0.75]).prior.tolist() == [0.25, 0.75]


# ------------------------------------------------------------------ ppbr.analysis


@pytest.mark.parametrize(("b", "beta_h", "beta_r"), [(0.2, 1.0, 1.0), (0.45, 0.5, 2.0)])
def test_advantage_follows_the_convention(b: float, beta_h: float, beta_r: float) -> None:
    # A_T(side, up) = Q^H2(side; T) − Q^H2(up; T) = 2x + 2y (paper, Running example).
    for convention in ("paper", "consistent"):
        x, y = paper_xy(b, beta_h, beta_r, convention)
        got = advantage(paper_game(b), "side", "up", 2, beta_h, beta_r, convention)
        assert got[0] == pytest.approx(2 * (x + y), abs=1e-12)
        assert -got[1] == pytest.approx(2 * (x - y), abs=1e-12)
    x_paper, _ = paper_xy(b, beta_h, beta_r, "paper")
    x_consistent, _ = paper_xy(b, beta_h, beta_r, "consistent")
    assert abs(x_paper - x_consistent) > 1e-3  # the cases tell the conventions apart


def test_advantage_defaults_to_level_2_at_beta_r_one() -> None:
    x, y = paper_xy(0.2, math.inf, 1.0, "paper")
    got = advantage(paper_game(0.2), "side", "up")
    assert got[0] == pytest.approx(2 * (x + y), abs=1e-12)
    x2, y2 = paper_xy(0.2, math.inf, 2.0, "paper")
    assert abs(2 * (x + y) - 2 * (x2 + y2)) > 1e-2  # β^R = 2 would be seen


def _reader_game() -> AssistanceGame:
    """x is worth 1 under a if the robot answers p, 1 under b if it answers q; y is worth 0.6
    under both whatever the robot does; H0 plays x under a and y under b."""
    return AssistanceGame(
        goals=("a", "b"),
        human_actions=("x", "y"),
        robot_actions=(("p", "q"), ("p", "q")),
        q_team=np.array([[[1.0, 0.0], [0.6, 0.6]], [[0.0, 1.0], [0.6, 0.6]]]),
        q_h0=np.array([[1.0, 0.0], [0.0, 1.0]]),
        prior=np.array([0.5, 0.5]),
    )


def test_leverage_map_follows_the_convention() -> None:
    # "paper": R1 reads x as a for sure and plays p with σ(10): Q^H2(x; a) ≈ 1 > 0.6, while
    # Q^H2(x; b) = σ(−10) < 0.6 and y stays 0.6: A*(a) = {x}, A*(b) = {y}, disjoint.
    assert leverage_map(_reader_game(), 10.0, 0.01, "paper") == {
        "a": frozenset({"x"}),
        "b": frozenset({"y"}),
    }
    # "consistent" at β^H = 0.01: R1 after x believes a with σ(0.01) ≈ 0.5025, plays p with
    # σ(10 · (2σ(0.01) − 1)) ≈ 0.5125: Q^H2(x; a) ≈ 0.51 and Q^H2(x; b) ≈ 0.49, both below 0.6,
    # so y is optimal for both goals and the leverage map is empty.
    p_after_x = sigma(0.01)
    plays_p = sigma(10.0 * (2 * p_after_x - 1))
    assert plays_p < 0.6 and 1 - plays_p < 0.6
    assert leverage_map(_reader_game(), 10.0, 0.01, "consistent") == {
        "a": frozenset(),
        "b": frozenset(),
    }


def test_optimal_sets_refuse_a_table_of_the_wrong_shape() -> None:
    game = paper_game(0.3)  # two goals, two human actions
    assert optimal_sets(game, np.array([[1.0, 0.0], [0.0, 1.0]])) == {
        "T": frozenset({"side"}),
        "L": frozenset({"up"}),
    }
    for bad in (np.zeros((2, 3)), np.zeros((3, 2)), np.zeros((2, 1)), np.zeros((1, 2))):
        with pytest.raises(ValueError):
            optimal_sets(game, bad)
    with pytest.raises(ValueError):  # one value per goal is not a table over actions
        optimal_sets(game, np.array([1.0, 0.0]))


def _one_step_game(follow_up: float) -> AssistanceGame:
    """Goal a: x then the robot's only move is worth `follow_up`, y is worth 1 = V^O(a); goal
    b: y is worth 1 = V^O(b). One robot action, so max_{a^R} Q^O is the entry itself."""
    return AssistanceGame(
        goals=("a", "b"),
        human_actions=("x", "y"),
        robot_actions=(("p",), ("p",)),
        q_team=np.array([[[follow_up], [1.0]], [[0.0], [1.0]]]),
        q_h0=np.zeros((2, 2)),
        prior=np.array([0.5, 0.5]),
    )


def test_zero_cost_pedagogy_counts_a_follow_up_at_the_tolerance_as_optimal() -> None:
    # Def. 3 with the core's tolerance atol · max(1, |v|) = 1e-9 here (SPEC section 1): a
    # follow-up exactly 1e-9 below V^O(a) is optimal (as argmax_mask's >= has it), 2e-9 is not.
    leverage = {"a": frozenset({"x"}), "b": frozenset({"y"})}
    assert zero_cost_pedagogy(_one_step_game(1.0 - 1e-9), leverage)
    assert not zero_cost_pedagogy(_one_step_game(1.0 - 2e-9), leverage)
    assert zero_cost_pedagogy(_one_step_game(1.0), leverage)


@pytest.mark.parametrize(
    ("beta_r", "named"),
    [
        (-1.0, r"^beta_r must be in \[0, inf\], got -1\.0$"),
        (math.nan, r"^beta_r must be in \[0, inf\], got nan$"),
        (0.0, r"^Algorithm 1 takes a finite beta_r > 0, got 0\.0$"),
        (math.inf, r"^Algorithm 1 takes a finite beta_r > 0, got inf$"),
    ],
)
def test_algorithm1_errors_name_beta_r(beta_r: float, named: str) -> None:
    with pytest.raises(BetaError, match=named):
        ppbr(paper_game(0.2), beta_r)


# ------------------------------------------------------------------ ppbr.logspace


def test_posterior_weighs_each_action_on_its_own_scale() -> None:
    # Goal 0 (prior ~1) makes action 1 cost 2 · β = 2000 nats; goals 1 and 2 have the
    # subnormal prior 1e-320 and rate action 1 at 0 and 0.003 below action 0. Bayes by hand:
    # b+(θ | a1) ∝ b(θ) π(a1 | θ) with π(a1 | 1) = 1/2, π(a1 | 2) = σ(−3), π(a1 | 0) = σ(−2000),
    # whose weight (< e^-2000) is nothing next to 1e-320 · σ(−3).
    prior = np.array([1.0, 1e-320, 1e-320])
    values = np.array([[2.0, 0.0], [0.0, 0.0], [0.003, 0.0]])
    post = boltzmann_posterior(prior, values, 1000.0)
    half, low = 0.5, sigma(-3.0)
    want = [0.0, half / (half + low), low / (half + low)]
    assert post[1].tolist() == pytest.approx(want, abs=1e-12)
    assert post[0, 0] == pytest.approx(1.0, abs=1e-12)


def test_off_model_mask_refuses_values_that_are_not_a_table() -> None:
    prior = np.array([0.5, 0.5])
    # (n_θ, n_a): action 0 is optimal for goal 0, action 1 for no goal, action 2 for goal 1.
    table = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    assert off_model_mask(prior, table).tolist() == [False, True, False]
    with pytest.raises(ValueError):
        off_model_mask(prior, np.array([1.0, 0.0]))


# ------------------------------------------------------------------ ppbr.report


def test_report_rows_must_match_the_game() -> None:
    game = paper_game(0.3)
    rows = np.array([[0.25, 0.75], [1.0, 0.0]])
    assert _by_action(game, rows) == {"side": {"T": 0.25, "L": 0.75}, "up": {"T": 1.0, "L": 0.0}}
    for bad in (np.full((2, 3), 1 / 3), np.full((3, 2), 0.5), np.ones((2, 1)), np.ones((1, 2))):
        with pytest.raises(ValueError):
            _by_action(game, bad)


# ------------------------------------------------------------------ ppbr.policies: humans


@pytest.mark.parametrize("name", ["h2", "h0"])
def test_level_humans_name_themselves_in_an_unknown_option(name: str) -> None:
    named = rf"^model '{name}' has no option\(s\) \['temperature'\]$"
    with pytest.raises(PolicyError, match=named):
        make_human(name, GOALS, "T", temperature=3)


def test_noisy_and_scripted_humans_refuse_unknown_options() -> None:
    with pytest.raises(PolicyError, match=r"^model 'noisy' has no option\(s\) \['temperature'\]$"):
        make_human("noisy", GOALS, "T", epsilon=0.2, temperature=3)
    with pytest.raises(PolicyError, match=r"^model 'scripted' has no option\(s\) \['speed'\]$"):
        make_human("scripted", GOALS, "T", script=["place"], speed=2)


def test_noisy_epsilon_is_a_probability() -> None:
    for bad in (1.5, 2.0, -0.1):
        with pytest.raises(PolicyError, match=rf"^epsilon must be in \[0, 1\], got {bad}$"):
            make_human("noisy", GOALS, "T", epsilon=bad)
    for good in (0.0, 1.0):
        make_human("noisy", GOALS, "T", epsilon=good)


@pytest.mark.parametrize("options", [{}, {"script": "up"}, {"script": []}])
def test_the_scripted_human_needs_a_list_of_labels(options: dict[str, object]) -> None:
    with pytest.raises(
        PolicyError, match="^the scripted human needs `script`: a list of action labels$"
    ):
        make_human("scripted", GOALS, "T", **options)


def test_an_unknown_model_lists_the_choices() -> None:
    with pytest.raises(PolicyError, match="; choose from h2, h0, scripted, noisy$"):
        make_human("h9", GOALS, "T")
    with pytest.raises(PolicyError, match="; choose from ppbr, ioc, oracle, prior-only$"):
        make_robot("r9", GOALS, [0.5, 0.5])


def test_a_scripted_action_that_is_not_available_lists_the_ones_that_are() -> None:
    # From a column of two a block goes beside the base or on top (beside the top cube it
    # would hang): A(s) = (side, up).
    human = make_human("scripted", GOALS, "T", script=["jump"])
    with pytest.raises(PolicyError, match=r"'jump' is not available at .*: \['side', 'up'\]$"):
        human.act(_up(), {}, np.random.default_rng(0))


def test_a_draw_of_zero_never_picks_an_action_of_probability_zero() -> None:
    # Under L at `up` (b(T) = 0.2, β^H = inf) H2 plays `up` with probability 1: Q^H2(up; L) =
    # 2(1 − y) > 2(1 − x) = Q^H2(side; L) since x > y whenever R1 believes T at all. A(s) is
    # (side, up), so the policy row is (0, 1) and a uniform draw of exactly 0 must give `up`.
    human = make_human("h2", GOALS, "L")
    assert human.act(_up(), {"T": 0.2, "L": 0.8}, Draws(0.0)).label == "up"
    # At the top of the range (1.0: outside [0, 1), but no source must index past the row).
    assert human.act(_up(), {"T": 0.2, "L": 0.8}, Draws(1.0)).label == "up"


def test_a_noisy_human_with_epsilon_zero_is_never_noisy() -> None:
    # ε = 0 on a first draw of exactly 0: no uniform move (which a second 0 would make
    # `side`, the first of A(s)), but H2, which plays `up` under L (previous test).
    human = make_human("noisy", GOALS, "L", epsilon=0.0)
    draws = Draws(0.0, 0.0)
    assert human.act(_up(), {"T": 0.2, "L": 0.8}, draws).label == "up"
    assert draws.calls == 2
    # ε = 1 on the same draws is the uniform move.
    noisy = make_human("noisy", GOALS, "L", epsilon=1.0)
    assert noisy.act(_up(), {"T": 0.2, "L": 0.8}, Draws(0.0, 0.0)).label == "side"


# ------------------------------------------------------------------ ppbr.policies: robots


def test_robot_prior_errors_carry_the_goal_error_and_a_point_mass_is_a_prior() -> None:
    named = r"^prior \[0\.5\] needs one entry per goal \['T', 'L'\]$"
    with pytest.raises(PolicyError, match=named):
        make_robot("ioc", GOALS, [0.5])
    with pytest.raises(PolicyError, match="^model 'ioc' has no option\\(s\\) \\['temperature'\\]$"):
        make_robot("ioc", GOALS, [0.5, 0.5], temperature=3)
    robot = make_robot("ioc", GOALS, [1.0, 0.0])
    assert robot.belief == {"T": 1.0, "L": 0.0}
    for bad in ([math.nan, 0.5], [math.nan, math.nan], [-0.5, 1.5], [0.5, 0.5 + 1e-8]):
        with pytest.raises(PolicyError, match="is not a distribution$"):
            make_robot("ioc", GOALS, bad)
    make_robot("ioc", GOALS, [0.5, 0.5 + 1e-10])  # within the 1e-9 of a game's prior


@pytest.mark.parametrize("name", ["ppbr", "ioc", "prior-only"])
def test_only_the_oracle_is_told_the_true_goal(name: str) -> None:
    robot = make_robot(name, GOALS, [0.5, 0.5], true_goal="T")
    assert getattr(robot, "true_goal") is None  # noqa: B009 (not part of the Robot protocol)
    oracle = make_robot("oracle", GOALS, [0.5, 0.5], true_goal="T")
    assert getattr(oracle, "true_goal") == "T"  # noqa: B009


def test_a_level_robot_abstains_on_an_off_model_action_by_default() -> None:
    # At `side`, side@corner (three blocks in an L on the table) is part of neither T (whose
    # table cells are a straight bar) nor L (two table cells): off-model for every level.
    corner = action_by_label(_side(), "side@corner")
    robot = LevelRobot("ppbr", GOALS, {"T": 0.5, "L": 0.5}, ModelParams())
    decision = robot.respond(_side(), corner, np.random.default_rng(0))
    assert decision.action is None and decision.off_model


OFF = "optimal for no goal in the belief's support"


def test_the_reasons_name_the_level_that_flags_the_action() -> None:
    corner = action_by_label(_side(), "side@corner")
    rng = np.random.default_rng(0)
    # At β^H = inf (Algorithm 1, separable here: side@inline for T, up for L) side@corner has
    # no goal under L^-1, and H2 plays it for no goal.
    assert ppbr(build_game(GOALS, _side(), [0.5, 0.5]), 1.0).action_separable
    at_inf = make_robot("ppbr", GOALS, [0.5, 0.5]).respond(_side(), corner, rng)
    assert at_inf.reason == f"abstain: 'side@corner' is off-model for H2: {OFF}"
    finite = make_robot("ppbr", GOALS, [0.5, 0.5], beta_h=2.0).respond(_side(), corner, rng)
    assert finite.reason == f"abstain: 'side@corner' is off-model for R3: {OFF}"
    ignore = make_robot("prior-only", GOALS, [0.5, 0.5]).respond(_side(), corner, rng)
    assert ignore.reason == "prior-only: ignores the human"


def _bar_action(label: str) -> Action:
    return action_by_label(_bar(), label)


def test_the_last_block_reports_both_posteriors_and_the_flag() -> None:
    # At the bar of three each goal needs one block and the robot has no move, so
    # Q^H2 = Q^O = Q^H0: under T only the block on the middle is right (T = bar + middle);
    # under L the bar holds L's base and foot and the column rises over the middle or an end:
    # A*(T) = {up@middle}, A*(L) = {up@end, up@middle}. Lemma 2 after up@middle at b = 1/2:
    # (1/2 / 1) : (1/2 / 2) = 2/3 : 1/3, for R1 and R3 alike; both goals score it +1.
    robot = make_robot("ppbr", GOALS, [0.5, 0.5])
    decision = robot.respond(_bar(), _bar_action("up@middle"), np.random.default_rng(0))
    want = {"T": 2 / 3, "L": 1 / 3}
    assert decision.action is None
    assert decision.r1_posterior == pytest.approx(want, abs=1e-12)
    assert decision.r3_posterior == pytest.approx(want, abs=1e-12)
    assert decision.belief == pytest.approx(want, abs=1e-12)
    assert decision.off_model is False
    assert decision.value == pytest.approx(1.0, abs=1e-12)
    # up@middle is H2-optimal for both goals: the game is not action-separable.
    assert decision.reason == "R3 (not action-separable) update on 'up@middle'; goal size reached"
    after_end = make_robot("ppbr", GOALS, [0.5, 0.5]).respond(
        _bar(), _bar_action("up@end"), np.random.default_rng(0)
    )
    assert after_end.reason == "R3 (not action-separable) update on 'up@end'; goal size reached"
    assert after_end.belief == pytest.approx({"T": 0.0, "L": 1.0}, abs=1e-12)


def test_an_illegal_placement_leaves_every_belief_at_the_prior() -> None:
    robot = make_robot("ppbr", GOALS, [0.3, 0.7])
    far = Action("teleport", parse_state("0,0,0;0,0,1;0,0,2;0,0,3"))
    decision = robot.respond(_up(), far, np.random.default_rng(0))
    prior = {"T": 0.3, "L": 0.7}
    assert decision.r1_posterior == prior and decision.r3_posterior == prior
    assert decision.belief == prior and robot.belief == prior
    assert decision.off_model is True and decision.value is None


def test_prefer_changes_nothing_without_a_tie() -> None:
    # After `side` at `up` with b(T) = 0.2, PPBR is sure of T and completing T is the unique
    # best move. Preferring that very move must neither change it nor skip the draw the robot
    # makes without a preference: seeded episodes share one generator with the human.
    side = action_by_label(_up(), "side")
    t_shape = parse_state("0,0,0;1,0,0;2,0,0;1,0,1")
    best = next(a.label for a in actions(side.successor) if a.successor == t_shape)
    plain_rng, prefer_rng = np.random.default_rng(3), np.random.default_rng(3)
    plain = make_robot("ppbr", GOALS, [0.2, 0.8]).respond(_up(), side, plain_rng)
    preferring = make_robot("ppbr", GOALS, [0.2, 0.8], prefer=(best,)).respond(
        _up(), side, prefer_rng)
    assert plain.action == preferring.action and plain.action is not None
    assert plain.action.successor == t_shape
    assert plain_rng.random() == prefer_rng.random()


def test_belief_dicts_need_one_value_per_goal() -> None:
    assert _as_dict(GOALS, np.array([0.25, 0.75])) == {"T": 0.25, "L": 0.75}
    for bad in (np.array([1.0]), np.array([0.2, 0.3, 0.5])):
        with pytest.raises(ValueError):
            _as_dict(GOALS, bad)
