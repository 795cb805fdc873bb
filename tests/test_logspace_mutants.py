"""Contracts of ppbr.logspace that the second mutation run (issue 14, round 2) found untested.

Every expected value is derived by hand: softmax and Bayes' rule with math.exp, tolerance sets
with dyadic values (exact in binary floating point) placed exactly at and just beyond
atol · max(1, max |v|), and the β = inf limit from its definition (the paper's Lemma 2 and
boltzmann_posterior's docstring): weights b(θ)/|A*(θ)| on the goals in supp(b) of least regret.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from ppbr.errors import BetaError
from ppbr.logspace import argmax_mask, boltzmann_posterior, check_beta, regret, softmax

# A tolerance large enough to write its sets with dyadic numbers: with max |v| = 1 it is 1/4.
WIDE = 0.25
TINY = 2.0**-1022  # the smallest normal float: still weighed linearly, exactly
SUB = 2.0**-1074  # the smallest subnormal: b / 2 underflows to 0, so it is weighed in log space


def test_check_beta_names_beta_by_default() -> None:
    with pytest.raises(BetaError, match=r"^beta must be in \[0, inf\], got -1\.0$"):
        check_beta(-1.0)
    with pytest.raises(BetaError, match=r"^beta must be a number in \[0, inf\], got 'abc'$"):
        check_beta("abc")  # type: ignore[arg-type]


def test_argmax_mask_keeps_an_entry_exactly_at_the_tolerance() -> None:
    # max |v| = 1: tolerance 1/4, so 0.75 is exactly at it (in) and 0.625 beyond (out).
    got = argmax_mask(np.array([1.0, 0.75, 0.625]), atol=WIDE)
    assert got.tolist() == [True, True, False]
    # max |v| = 4: tolerance 1, so 3.0 is exactly at it and 2.875 beyond.
    got = argmax_mask(np.array([4.0, 3.0, 2.875]), atol=WIDE)
    assert got.tolist() == [True, True, False]


def test_regret_is_zero_inside_each_rows_own_tolerance() -> None:
    # Row 0: max 1, tolerance 1/4: 0.875 is optimal (regret 0), 0.5 has regret 1/2.
    # Row 1: max 0, max |v| = 1/2 so tolerance 1/4: -0.125 optimal, -0.5 regret 1/2 (its
    # entries are all far below row 0's maximum: the tolerance set is per row).
    values = np.array([[1.0, 0.875, 0.5], [0.0, -0.125, -0.5]])
    assert regret(values, atol=WIDE).tolist() == [[0.0, 0.0, 0.5], [0.0, 0.0, 0.5]]


def test_softmax_at_infinite_beta_uses_the_tolerance_asked() -> None:
    got = softmax(np.array([1.0, 0.875, 0.5]), math.inf, atol=WIDE)
    assert got.tolist() == [0.5, 0.5, 0.0]


def test_softmax_computes_in_double_precision_whatever_the_input() -> None:
    e = math.exp(1.0)
    got = softmax(np.array([0.0, 1.0], dtype=np.float32), 1.0)
    assert got.dtype == np.float64
    assert got.tolist() == pytest.approx([1.0 / (1.0 + e), e / (1.0 + e)], rel=1e-14, abs=0)


def test_boltzmann_posterior_computes_in_double_precision_whatever_the_input() -> None:
    # π(a0 | θ0) = e / (1 + e), π(a0 | θ1) = 1 / (1 + e²) (rows of different log-sum-exp, so
    # a rounding of either does not cancel); uniform prior: Bayes normalises their ratio.
    e = math.exp(1.0)
    values = np.array([[1.0, 0.0], [0.0, 2.0]], dtype=np.float32)
    got = boltzmann_posterior(np.array([0.5, 0.5]), values, 1.0)
    assert got.dtype == np.float64
    likelihoods = [(e / (1 + e), 1 / (1 + e**2)), (1 / (1 + e), e**2 / (1 + e**2))]  # a0, a1
    for row, (p0, p1) in enumerate(likelihoods):
        want = [p0 / (p0 + p1), p1 / (p0 + p1)]
        assert got[row].tolist() == pytest.approx(want, rel=1e-14, abs=0)


def test_limit_posterior_least_regret_at_and_beyond_the_tolerance() -> None:
    # Action a1 is optimal for no goal: off-model, read as the goals of least regret.
    # Regrets of a1: θ0 1/2, θ1 3/4 (exactly least + 1/4: in), θ2 7/8 (beyond: out).
    # Every |A*(θ)| = 1, so the weights are b(θ) on {θ0, θ1}: (1/4, 1/4) -> (1/2, 1/2, 0).
    values = np.array([[1.0, 0.5], [1.0, 0.25], [1.0, 0.125]])
    prior = np.array([0.25, 0.25, 0.5])
    got = boltzmann_posterior(prior, values, math.inf, atol=WIDE)
    assert got[1].tolist() == [0.5, 0.5, 0.0]
    assert got[0].tolist() == [0.25, 0.25, 0.5]  # a0 optimal for all: the prior


def test_limit_posterior_reads_regret_with_the_tolerance_asked() -> None:
    # atol 1/4: a1 (0.875) is optimal for θ0 (A*(θ0) = {a0, a1}), regret 0; for θ1 (0.625)
    # its regret is 3/8 > 0 + 1/4. Lemma 2: after a1 only θ0 remains.
    # After a0 (optimal for both): b/|A*| = (1/2 / 2, 1/2 / 1) -> (1/3, 2/3).
    values = np.array([[1.0, 0.875], [1.0, 0.625]])
    got = boltzmann_posterior(np.array([0.5, 0.5]), values, math.inf, atol=WIDE)
    assert got[1].tolist() == [1.0, 0.0]
    assert got[0].tolist() == pytest.approx([1 / 3, 2 / 3], rel=1e-15, abs=0)


def test_limit_posterior_keeps_the_smallest_normal_prior_exact() -> None:
    # Both goals have the same values, |A*| = 1: the posterior is the prior normalised,
    # (2^-1022, 1) / (1 + 2^-1022), which rounds to exactly (2^-1022, 1.0).
    values = np.array([[1.0, 0.0], [1.0, 0.0]])
    got = boltzmann_posterior(np.array([TINY, 1.0]), values, math.inf)
    assert got.tolist() == [[TINY, 1.0], [TINY, 1.0]]


def test_limit_posterior_weighs_subnormal_priors_by_their_argmax_sets_per_action() -> None:
    # A*(θ0) = {a0}, A*(θ1) = {a1}, A*(θ2) = {a0, a1}; prior (1, 2^-1074, 2^-1074).
    # After a1: goals θ1, θ2 with weights 2^-1074 / 1 and 2^-1074 / 2 -> (0, 2/3, 1/3).
    # After a0: θ0 (1) and θ2 (2^-1075): θ2's share 2^-1075 is below the least subnormal.
    values = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    got = boltzmann_posterior(np.array([1.0, SUB, SUB]), values, math.inf)
    assert got[1].tolist() == pytest.approx([0.0, 2 / 3, 1 / 3], rel=1e-12, abs=0)
    assert got[0].tolist() == pytest.approx([1.0, 0.0, 0.0], rel=0, abs=SUB)


@pytest.mark.parametrize("shape", [(3,), (2, 2, 2), ()])
def test_regret_refuses_anything_but_a_table(shape: tuple[int, ...]) -> None:
    """Regret is per row of a (goals, actions) table; a vector or a 3-D array is refused."""
    message = rf"^regret needs a \(goals, actions\) table, got shape {re.escape(str(shape))}$"
    with pytest.raises(ValueError, match=message):
        regret(np.zeros(shape))
    assert regret(np.zeros((1, 1))).shape == (1, 1)
