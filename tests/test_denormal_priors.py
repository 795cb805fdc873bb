"""Every prior the validator accepts gives finite, normalised beliefs (issue 9).

Denormal entries such as 5e-324 are valid (non-negative, the sum is 1 within 1e-9), and
b(θ)/|A*(θ)| underflows to 0 for them: the β^H = inf limit must still be a distribution.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ppbr import levels
from ppbr.analysis import ioc_ceiling, ppbr
from ppbr.game import AssistanceGame
from ppbr.paper_game import paper_game
from ppbr.random_game import random_game
from ppbr.report import analysis_report
from scenarios.cli import main

TINY = [0.0, 5e-324, 1e-320, 2.2250738585072014e-308, 1e-300, 1e-200, 1e-30, 1e-12]
BETAS = [0.0, 1e-3, 0.5, 1.0, 7.0, 1e3, 1e6, math.inf]


@st.composite
def priors(draw: st.DrawFn, n_goals: int) -> np.ndarray:
    """A prior the validator accepts: tiny entries (denormals, zeros) and one that holds the
    rest of the mass, or a Dirichlet-like draw with some entries replaced by tiny ones."""
    tiny = draw(st.lists(st.sampled_from(TINY), min_size=n_goals, max_size=n_goals))
    big = draw(st.integers(0, n_goals - 1))
    values = np.array(tiny, dtype=float)
    if draw(st.booleans()):
        # Another moderate entry besides the one that holds the rest.
        other = (big + 1) % n_goals
        values[other] = draw(st.floats(0.01, 0.6))
    values[big] = 0.0
    values[big] = 1.0 - values.sum()
    return values


def check_rows(array: np.ndarray, what: str) -> None:
    assert np.all(np.isfinite(array)), (what, array)
    assert np.all(array >= 0.0), (what, array)
    assert np.allclose(array.sum(axis=-1), 1.0, rtol=0, atol=1e-12), (what, array)


def check_game(game: AssistanceGame, beta: float) -> None:
    support = game.prior > 0
    for convention in levels.CONVENTIONS:
        r1 = levels.r1_posterior(game, beta)
        r3 = levels.r3_posterior(game, beta, 1.0, convention)
        for name, post in (("r1", r1), ("r3", r3)):
            check_rows(post, f"{name} {convention} beta={beta}")
            assert np.all(post[:, ~support] == 0.0), (name, post)
        check_rows(levels.h0_policy(game, beta), "h0")
        check_rows(levels.r1_policy(game, beta, beta), "r1 policy")
        check_rows(levels.h2_policy(game, beta, 1.0, convention), "h2")
        check_rows(levels.r3_policy(game, beta, 1.0, convention), "r3 policy")
        assert np.all(np.isfinite(levels.h2_values(game, beta, 1.0, convention)))
        for level in levels.LEVELS:
            levels.off_model(game, level, 1.0, convention, beta)
        report = analysis_report(game, beta_r=1.0, beta_h=beta, convention=convention)
        json.dumps(report, allow_nan=False)
    check_rows(ioc_ceiling(game), "ioc ceiling")
    result = ppbr(game, 1.0)
    check_rows(result.r3_posterior, "algorithm 1 r3")
    check_rows(result.r3_policy, "algorithm 1 r3 policy")


@settings(max_examples=40, deadline=None)
@given(data=st.data(), seed=st.integers(0, 2**32 - 1), beta=st.sampled_from(BETAS))
def test_every_valid_prior_gives_distributions(data: st.DataObject, seed: int, beta: float) -> None:
    rng = np.random.default_rng(seed)
    n_goals = int(rng.integers(2, 5))
    game = random_game(rng, n_goals, int(rng.integers(1, 5)), int(rng.integers(1, 4)), ragged=True)
    game = game.with_prior(data.draw(priors(n_goals)))
    check_game(game, beta)


@settings(max_examples=20, deadline=None)
@given(beta=st.floats(0.0, 1e6) | st.just(math.inf), tiny=st.sampled_from(TINY))
def test_denormal_priors_on_the_paper_game(beta: float, tiny: float) -> None:
    for prior_t in (tiny, 1.0 - tiny):
        check_game(paper_game(prior_t), beta)


def test_the_ioc_ceiling_of_a_denormal_prior_is_its_limit() -> None:
    # b(T) = 5e-324 at PartialUp: L has two H0-optimal actions, so b(L)/|A*(L)| is fine but
    # a denormal b(L) / 2 is 0.0. `up` is H0-optimal for L alone: its posterior is L = 1.
    game = paper_game(1.0).with_prior([1.0, 5e-324])
    limit = ioc_ceiling(game)
    assert limit[1].tolist() == [0.0, 1.0]
    assert limit[0, 0] == 1.0 and 0.0 <= limit[0, 1] < 1e-300


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    code = main(list(argv))
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return captured.out


def test_analyze_a_denormal_prior_gives_finite_json(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_cli(
        capsys, "analyze", "--goals", "L,T", "--state", "up", "--prior", "5e-324", "--json"
    )

    def no_constants(name: str) -> float:
        raise AssertionError(f"{name} in the analyze JSON")

    report = json.loads(out, parse_constant=no_constants)
    assert report["prior"] == {"L": 5e-324, "T": 1.0}
    for key in ("r1_posterior", "r3_posterior", "ioc_ceiling"):
        for action, posterior in report[key].items():
            assert math.isclose(sum(posterior.values()), 1.0, abs_tol=1e-12), (key, action)


@pytest.mark.parametrize("robot", ["ioc", "ppbr"])
def test_sweep_with_a_denormal_prior_runs(capsys: pytest.CaptureFixture[str], robot: str) -> None:
    out = run_cli(
        capsys, "sweep", "--symbolic", "--goals", "L,T", "--priors", "5e-324",
        "--robots", robot, "--episodes", "1", "--json",
    )  # fmt: skip
    rows = json.loads(out)["rows"]
    assert rows and {row["robot"] for row in rows} == {robot}
    for row in rows:
        assert row["prior"] == 5e-324 and 0.0 <= row["success_rate"] <= 1.0
