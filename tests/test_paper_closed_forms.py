"""Independent oracles: the paper's running example at finite β, derived by hand.

At s = PartialUp (paper, "Running example"), rows a^H in (side, up), columns a^R in (side, up):
R_T = [[2, 0], [0, -2]], R_L = [[0, 2], [2, 0]]; Q^H0(·; T) = (1, -1), Q^H0(·; L) = (1, 1).
With σ(z) = 1 / (1 + e^-z) and b = b(T):

- H0: π^H0(side | T) = σ(2β^H), π^H0(side | L) = 1/2.
- R1 after side: p(β^H) = b σ(2β^H) / (b σ(2β^H) + (1 − b)/2), and p(∞) = 2b / (1 + b).
- x = π^R1(side | side) = σ(β^R (2p − 2(1 − p))); y = π^R1(up | up) = σ(−2β^R) (the gap after
  `up` is 2 whatever R1 believes).
- Q^H2(side; T) = 2x, Q^H2(up; T) = −2y, Q^H2(side; L) = 2(1 − x), Q^H2(up; L) = 2(1 − y).
- H2: π^H2(side | T) = σ(β^H (2x + 2y)), π^H2(side | L) = σ(2β^H (y − x)); R3 is Bayes on it.

"paper" puts p(∞) into x, "consistent" puts p(β^H). Every number here is computed with
math.exp from these formulas, never by ppbr.levels.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import numpy as np
import pytest

from ppbr.analysis import advantage, human_values, ppbr
from ppbr.errors import BetaError
from ppbr.game import AssistanceGame
from ppbr.levels import (
    h0_policy,
    h2_policy,
    h2_values,
    off_model,
    r1_posterior,
    r3_policy,
    r3_posterior,
)
from ppbr.paper_game import paper_game
from ppbr.report import analysis_report

# (prior b(T), β^H, β^R): finite β^H where the conventions differ, both sides of b = 1/3.
CASES = [(0.2, 1.0, 1.0), (0.1, 0.5, 2.0), (0.45, 3.0, 0.7), (0.3, 1.7, 1.3)]


def sigma(z: float) -> float:
    return 1.0 / (1.0 + math.exp(-z))


def r1_side(b: float, beta_h: float) -> float:
    """b^R1+(T | side) at β^H (inf: the IOC ceiling 2b / (1 + b))."""
    if beta_h == math.inf:
        return 2 * b / (1 + b)
    lik_t = sigma(2 * beta_h)
    return b * lik_t / (b * lik_t + (1 - b) / 2)


def r1_up(b: float, beta_h: float) -> float:
    """b^R1+(T | up) at finite β^H."""
    lik_t = 1 - sigma(2 * beta_h)
    return b * lik_t / (b * lik_t + (1 - b) / 2)


def xy(b: float, beta_h: float, beta_r: float, convention: str) -> tuple[float, float]:
    p = r1_side(b, math.inf if convention == "paper" else beta_h)
    return sigma(beta_r * (2 * p - 2 * (1 - p))), sigma(-2 * beta_r)


def q_h2(b: float, beta_h: float, beta_r: float, convention: str) -> list[list[float]]:
    """[[Q^H2(side; T), Q^H2(up; T)], [Q^H2(side; L), Q^H2(up; L)]]."""
    x, y = xy(b, beta_h, beta_r, convention)
    return [[2 * x, -2 * y], [2 * (1 - x), 2 * (1 - y)]]


def r3(b: float, beta_h: float, beta_r: float, convention: str) -> tuple[float, float]:
    """(b^R3+(T | side), b^R3+(T | up)) at finite β^H."""
    x, y = xy(b, beta_h, beta_r, convention)
    side_t = sigma(beta_h * (2 * x + 2 * y))
    side_l = sigma(2 * beta_h * (y - x))
    after_side = b * side_t / (b * side_t + (1 - b) * side_l)
    after_up = b * (1 - side_t) / (b * (1 - side_t) + (1 - b) * (1 - side_l))
    return after_side, after_up


@pytest.mark.parametrize(("b", "beta_h", "beta_r"), CASES)
def test_h0_and_r1_at_finite_beta_h(b: float, beta_h: float, beta_r: float) -> None:
    game = paper_game(b)
    assert h0_policy(game, beta_h)[0, 0] == pytest.approx(sigma(2 * beta_h), abs=1e-12)
    post = r1_posterior(game, beta_h)
    assert post[0, 0] == pytest.approx(r1_side(b, beta_h), abs=1e-12)
    assert post[1, 0] == pytest.approx(r1_up(b, beta_h), abs=1e-12)


@pytest.mark.parametrize("convention", ["paper", "consistent"])
@pytest.mark.parametrize(("b", "beta_h", "beta_r"), CASES)
def test_q_h2_and_r3_at_finite_beta_h(
    b: float, beta_h: float, beta_r: float, convention: str
) -> None:
    game = paper_game(b)
    expected = q_h2(b, beta_h, beta_r, convention)
    assert h2_values(game, beta_h, beta_r, convention) == pytest.approx(
        np.array(expected), abs=1e-12
    )
    policy = h2_policy(game, beta_h, beta_r, convention)
    x, y = xy(b, beta_h, beta_r, convention)
    assert policy[0, 0] == pytest.approx(sigma(beta_h * (2 * x + 2 * y)), abs=1e-12)
    assert policy[1, 0] == pytest.approx(sigma(2 * beta_h * (y - x)), abs=1e-12)
    side, up = r3(b, beta_h, beta_r, convention)
    post = r3_posterior(game, beta_h, beta_r, convention)
    assert post[0, 0] == pytest.approx(side, abs=1e-12)
    assert post[1, 0] == pytest.approx(up, abs=1e-12)
    assert post.sum(axis=1) == pytest.approx([1.0, 1.0], abs=1e-12)


@pytest.mark.parametrize(("b", "beta_h", "beta_r"), CASES)
def test_the_conventions_differ_by_the_hand_derived_amount(
    b: float, beta_h: float, beta_r: float
) -> None:
    game = paper_game(b)
    gap = h2_values(game, beta_h, beta_r, "consistent") - h2_values(game, beta_h, beta_r, "paper")
    want = np.array(q_h2(b, beta_h, beta_r, "consistent")) - np.array(
        q_h2(b, beta_h, beta_r, "paper")
    )
    assert np.abs(want).max() > 1e-4  # the case tells the conventions apart
    assert gap == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize(("b", "beta_r"), [(0.2, 1.0), (0.1, 2.0), (0.45, 0.7)])
def test_pedagogic_advantages_of_the_running_example(b: float, beta_r: float) -> None:
    # A_T = 2(x + y) and −A_L = 2(x − y) (paper, Running example), at the β^H → ∞ limit.
    x, y = xy(b, math.inf, beta_r, "paper")
    a = advantage(paper_game(b), "side", "up", beta_r=beta_r)
    assert a[0] == pytest.approx(2 * (x + y), abs=1e-12)
    assert -a[1] == pytest.approx(2 * (x - y), abs=1e-12)


@pytest.mark.parametrize("convention", ["paper", "consistent"])
@pytest.mark.parametrize(("b", "beta_h", "beta_r"), CASES)
def test_analysis_report_posteriors_are_at_the_beta_h_asked(
    b: float, beta_h: float, beta_r: float, convention: str
) -> None:
    report = analysis_report(paper_game(b), beta_r=beta_r, beta_h=beta_h, convention=convention)
    r1 = report["r1_posterior"]
    assert isinstance(r1, dict)
    assert r1["side"]["T"] == pytest.approx(r1_side(b, beta_h), abs=1e-12)
    assert r1["up"]["T"] == pytest.approx(r1_up(b, beta_h), abs=1e-12)
    # The IOC ceiling stays the β^H → ∞ limit whatever β^H is asked.
    ceiling = report["ioc_ceiling"]
    assert isinstance(ceiling, dict)
    assert ceiling["side"]["T"] == pytest.approx(2 * b / (1 + b), abs=1e-12)
    side, up = r3(b, beta_h, beta_r, convention)
    r3_report = report["r3_posterior"]
    assert isinstance(r3_report, dict)
    assert r3_report["side"]["T"] == pytest.approx(side, abs=1e-12)
    assert r3_report["up"]["T"] == pytest.approx(up, abs=1e-12)
    values = report["h2_values"]
    assert isinstance(values, dict)
    expected = q_h2(b, beta_h, beta_r, convention)
    assert values["T"]["side"] == pytest.approx(expected[0][0], abs=1e-12)
    assert values["L"]["up"] == pytest.approx(expected[1][1], abs=1e-12)


def h0_but_not_h2_game() -> AssistanceGame:
    """y is H0-optimal for goal a but optimal for no goal under H2; z is the reverse.

    One robot action, so π^R1 is trivial and Q^H2 = Q^O: (1, 0, 1) under both goals, while
    Q^H0 is (1, 1, −5) under a and (1, 0, −5) under b.
    """
    return AssistanceGame(
        goals=("a", "b"),
        human_actions=("x", "y", "z"),
        robot_actions=(("p",), ("p",), ("p",)),
        q_team=[[[1.0], [0.0], [1.0]], [[1.0], [0.0], [1.0]]],
        q_h0=[[1.0, 1.0, -5.0], [1.0, 0.0, -5.0]],
        prior=[0.4, 0.6],
    )


@pytest.mark.parametrize(("beta_h", "convention"), [(math.inf, "paper"), (2.0, "consistent")])
def test_off_model_at_r3_is_read_from_q_h2_not_q_h0(beta_h: float, convention: str) -> None:
    game = h0_but_not_h2_game()
    assert off_model(game, "r1").tolist() == [False, False, True]
    assert off_model(game, "r3", 1.0, convention, beta_h).tolist() == [False, True, False]
    report = analysis_report(game, beta_h=beta_h, convention=convention)
    assert report["off_model"] == {"x": False, "y": True, "z": False}
    assert report["off_model_r1"] == {"x": False, "y": False, "z": True}


REPORT_ALL_KEYS = {
    "goals", "actions", "robot_actions", "prior", "beta_h", "beta_r", "convention",
    "oracle_value", "h0_optimal", "ioc_ceiling", "r1_posterior", "h2_values", "h2_optimal",
    "leverage", "action_separable", "algorithm1", "r3_posterior", "r3_policy", "off_model",
    "off_model_r1",
}  # fmt: skip


def test_analysis_report_keys_defaults_and_plain_entries() -> None:
    report = analysis_report(paper_game(0.2))
    assert set(report) == REPORT_ALL_KEYS
    assert report["beta_r"] == 1.0 and report["beta_h"] == "inf"
    assert report["convention"] == "paper"
    assert report["goals"] == ["T", "L"] and report["actions"] == ["side", "up"]
    assert report["robot_actions"] == {"side": ["side", "up"], "up": ["side", "up"]}
    assert report["prior"] == {"T": 0.2, "L": 0.8}
    assert report["oracle_value"] == {"T": 2.0, "L": 2.0}  # max of R_T and of R_L
    finite = analysis_report(paper_game(0.2), beta_r=0.5, beta_h=3.0)
    assert finite["beta_h"] == 3.0 and finite["beta_r"] == 0.5
    json.dumps(finite, allow_nan=False)


@pytest.mark.parametrize("convention", ["paper", "consistent"])
def test_analysis_report_r3_policy_follows_the_convention(convention: str) -> None:
    # At b = 0.375, β^H = 0.5, β^R = 2 the conventions put b^R3+(T | side) on either side of
    # 1/2: R3 then follows `side` with T's block (value 2b vs 2(1 − b)) or L's.
    b, beta_h, beta_r = 0.375, 0.5, 2.0
    side, _ = r3(b, beta_h, beta_r, convention)
    paper_side, _ = r3(b, beta_h, beta_r, "paper")
    consistent_side, _ = r3(b, beta_h, beta_r, "consistent")
    assert paper_side > 0.5 > consistent_side
    report = analysis_report(paper_game(b), beta_r=beta_r, beta_h=beta_h, convention=convention)
    policy = report["r3_policy"]
    assert isinstance(policy, dict)
    want = {"side": 1.0, "up": 0.0} if side > 0.5 else {"side": 0.0, "up": 1.0}
    assert policy["side"] == want
    assert policy["up"] == {"side": 1.0, "up": 0.0}  # after `up`, side is worth 2 more


def finite_off_model_game() -> AssistanceGame:
    """x is H2-optimal for a only if R1 reads it: Q^O(x, p) = (1, 0), Q^O(x, q) = (0, 1) and
    y is worth 0.6 under both goals whatever the robot does. At β^H = inf, R1 after x is sure
    of a and plays p (β^R = 10): Q^H2(x; a) ≈ 1 > 0.6. At β^H = 0.01 ("consistent") R1 keeps
    the prior after x, plays p and q half-half: Q^H2(x; a) ≈ 0.5 < 0.6, x is optimal for no goal.
    """
    return AssistanceGame(
        goals=("a", "b"),
        human_actions=("x", "y"),
        robot_actions=(("p", "q"), ("p", "q")),
        q_team=[[[1.0, 0.0], [0.6, 0.6]], [[0.0, 1.0], [0.6, 0.6]]],
        q_h0=[[1.0, 0.0], [0.0, 1.0]],
        prior=[0.5, 0.5],
    )


def test_off_model_at_r3_is_at_the_beta_h_asked() -> None:
    game = finite_off_model_game()
    assert off_model(game, "r3", 10.0, "consistent", math.inf).tolist() == [False, False]
    assert off_model(game, "r3", 10.0, "consistent", 0.01).tolist() == [True, False]
    assert off_model(game, "r3", 10.0, "paper", 0.01).tolist() == [False, False]
    report = analysis_report(game, beta_r=10.0, beta_h=0.01, convention="consistent")
    assert report["off_model"] == {"x": True, "y": False}
    assert report["off_model_r1"] == {"x": False, "y": False}


@pytest.mark.parametrize(
    ("options", "named"),
    [
        ({"beta_r": -1.0}, "^beta_r must"),
        ({"beta_h": math.nan}, "^beta_h must"),
        ({"convention": "x"}, "'x'"),
    ],
)
def test_analysis_report_errors_name_the_bad_option(options: dict[str, object], named: str) -> None:
    with pytest.raises(ValueError, match=named):
        analysis_report(paper_game(0.2), **options)  # type: ignore[arg-type]


def test_off_model_at_r3_defaults_to_beta_r_one() -> None:
    # As finite_off_model_game but y is worth 0.8: after x, R1 (sure of a) plays p with
    # probability σ(β^R), so Q^H2(x; a) = 0.731 < 0.8 at β^R = 1 (x off-model) and 0.881 at 2.
    game = AssistanceGame(
        goals=("a", "b"),
        human_actions=("x", "y"),
        robot_actions=(("p", "q"), ("p", "q")),
        q_team=[[[1.0, 0.0], [0.8, 0.8]], [[0.0, 1.0], [0.8, 0.8]]],
        q_h0=[[1.0, 0.0], [0.0, 1.0]],
        prior=[0.5, 0.5],
    )
    assert sigma(1.0) < 0.8 < sigma(2.0)
    assert off_model(game, "r3").tolist() == [True, False]
    assert off_model(game, "r3", 2.0).tolist() == [False, False]


@pytest.mark.parametrize(
    ("call", "named"),
    [
        (lambda g: h0_policy(g, -1.0), "^beta_h must"),
        (lambda g: r1_posterior(g, math.nan), "^beta_h must"),
        (lambda g: h2_policy(g, 1.0, -2.0), "^beta_r must"),
        (lambda g: r3_policy(g, 1.0, 1.0, "paper", -1.0), "^beta_r3 must"),
        (lambda g: r3_posterior(g, -1.0, 1.0), "^beta_h must"),
    ],
)
def test_level_errors_name_the_beta(call: Callable[[AssistanceGame], object], named: str) -> None:
    with pytest.raises(BetaError, match=named):
        call(paper_game(0.2))


def test_human_values_defaults_and_convention() -> None:
    game = paper_game(0.2)
    # Defaults: level 2 at β^H = inf, β^R = 1, the paper convention.
    assert human_values(game, 2) == pytest.approx(
        np.array(q_h2(0.2, math.inf, 1.0, "paper")), abs=1e-12
    )
    consistent = human_values(game, 2, 1.5, 0.7, "consistent")
    assert consistent == pytest.approx(np.array(q_h2(0.2, 1.5, 0.7, "consistent")), abs=1e-12)
    assert human_values(game, 0).tolist() == [[1.0, -1.0], [1.0, 1.0]]


def test_algorithm1_reports_the_limiting_q_h2() -> None:
    result = ppbr(paper_game(0.2), 1.5)
    assert result.h2_values == pytest.approx(np.array(q_h2(0.2, math.inf, 1.5, "paper")), abs=1e-12)
