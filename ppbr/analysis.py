"""The paper's analysis: IOC ceiling (Lemma 2), level-k advantage (Def. 1), pedagogic leverage
(Def. 2), zero-cost pedagogy (Def. 3), action separability (Def. 4) and Algorithm 1 (PPBR)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ppbr.errors import BetaError, ConventionError
from ppbr.game import AssistanceGame
from ppbr.levels import expected_team_values, h2_values, r1_posterior
from ppbr.logspace import argmax_mask, boltzmann_posterior, check_beta, softmax, tolerance

Leverage = dict[str, frozenset[str]]


def ioc_ceiling(game: AssistanceGame) -> np.ndarray:
    """b^R1+_∞(θ | a^H) = lim_{β^H→∞} b^R1+ (Lemma 2), shape (n_h, n_g).

    For a^H H0-optimal for some goal: b(θ)/|A^H0*(θ)| on the goals where it is optimal,
    normalised; otherwise the least-regret limit (SPEC section 1).
    """
    return r1_posterior(game, math.inf)


def human_values(
    game: AssistanceGame,
    level: int,
    beta_h: float = math.inf,
    beta_r: float = 1.0,
    convention: str = "paper",
) -> np.ndarray:
    """Q^Hk for k = 0 (Q^H0, β-free) or k = 2 (Q^H2), shape (n_g, n_h)."""
    if level == 0:
        return game.q_h0
    if level == 2:
        return h2_values(game, beta_h, beta_r, convention)
    raise ConventionError(f"unknown human level {level!r}; choose 0 or 2")


def advantage(
    game: AssistanceGame,
    action: str,
    other: str,
    level: int = 2,
    beta_h: float = math.inf,
    beta_r: float = 1.0,
    convention: str = "paper",
) -> np.ndarray:
    """A^Hk_θ(a, ã) = Q^Hk(a; θ) − Q^Hk(ã; θ) for every goal (Def. 1), shape (n_g,)."""
    values = human_values(game, level, beta_h, beta_r, convention)
    return values[:, game.human_index(action)] - values[:, game.human_index(other)]


def optimal_sets(game: AssistanceGame, values: np.ndarray) -> Leverage:
    """{θ: argmax_a values[θ, a]} with the core's relative tolerance."""
    mask = argmax_mask(values, axis=1)
    return {
        goal: frozenset(a for a, m in zip(game.human_actions, row, strict=True) if m)
        for goal, row in zip(game.goals, mask, strict=True)
    }


def leverage_from_sets(sets: Leverage) -> Leverage:
    """Def. 2: L(θ) = A*(θ) if it is disjoint from every other goal's A*, else ∅."""
    return {
        goal: actions
        if all(not (actions & other) for g, other in sets.items() if g != goal)
        else frozenset()
        for goal, actions in sets.items()
    }


def leverage_map(
    game: AssistanceGame,
    beta_r: float,
    beta_h: float = math.inf,
    convention: str = "paper",
) -> Leverage:
    """The pedagogic leverage map L^H2_{s,b} (Def. 2) from the H2-optimal sets of Q^H2."""
    return leverage_from_sets(optimal_sets(game, h2_values(game, beta_h, beta_r, convention)))


def fully_populated(leverage: Leverage) -> bool:
    """Every goal has a non-empty leverage set."""
    return all(leverage.values())


def zero_cost_pedagogy(game: AssistanceGame, leverage: Leverage) -> bool:
    """Def. 3: L is fully populated and max_{a^R} Q^O(a^H, a^R; θ) = V^O(θ) ∀ a^H ∈ L(θ)."""
    if set(leverage) != set(game.goals) or not fully_populated(leverage):
        return False
    best = game.q_team.max(axis=2)  # (n_g, n_h): oracle robot follow-up value
    v_o = game.oracle_values()
    tol = tolerance(game.q_team.reshape(game.n_goals, -1), axis=1)[:, 0]
    for g, goal in enumerate(game.goals):
        for action in leverage[goal]:
            if best[g, game.human_index(action)] < v_o[g] - tol[g]:
                return False
    return True


def action_separable(game: AssistanceGame, leverage: Leverage) -> bool:
    """Def. 4 applied to a leverage map: fully populated and zero-cost.

    A Def. 2 map is fully populated iff no two goals' optimal sets meet, and then it equals
    those sets: this is both of Algorithm 1's early exits.
    """
    return zero_cost_pedagogy(game, leverage)


@dataclass(frozen=True, eq=False)
class PPBRResult:
    """Algorithm 1's output and the limiting (β^H, β^R3 → ∞) H2/R3 quantities.

    `leverage` is the Def. 2 map even when the game is not separable (where Algorithm 1 itself
    returns ∅), so that callers can see why. Arrays: h2_values and h2_policy (n_g, n_h),
    r3_posterior (n_h, n_g), r3_policy (n_h, n_r_max).
    """

    action_separable: bool
    leverage: Leverage
    h2_values: np.ndarray
    h2_policy: np.ndarray
    r3_posterior: np.ndarray
    r3_policy: np.ndarray

    def inverse_leverage(self) -> dict[str, str]:
        """L^{-1}: leveraging action -> the goal it identifies."""
        return {a: goal for goal, actions in self.leverage.items() for a in actions}


def ppbr(game: AssistanceGame, beta_r: float) -> PPBRResult:
    """Algorithm 1 at finite β^R > 0: Q^H2 from the β^H → ∞ R1 posterior and π^R1(β^R).

    Cost O(|Θ||A^H||A^R|): every step is one pass over q_team. The limiting H2 policy is
    uniform on A^H2*(θ); the R3 posterior is the β^H → ∞ Bayes limit (the indicator of
    L^{-1}(a^H) when separable); the R3 policy is uniform on the argmax of E_{b^R3+}[Q^O].
    """
    beta_r = check_beta(beta_r, "beta_r")
    if not 0.0 < beta_r < math.inf:
        raise BetaError(f"Algorithm 1 takes a finite beta_r > 0, got {beta_r!r}")
    values = h2_values(game, math.inf, beta_r, "paper")
    sets = optimal_sets(game, values)
    leverage = leverage_from_sets(sets)
    separable = action_separable(game, leverage)
    # R3 from the same Q^H2 (one pass each), as r3_posterior / r3_policy at β^H = inf would.
    posterior = boltzmann_posterior(game.prior, values, math.inf)
    return PPBRResult(
        action_separable=separable,
        leverage=leverage,
        h2_values=values,
        h2_policy=softmax(values, math.inf, axis=1),
        r3_posterior=posterior,
        r3_policy=softmax(expected_team_values(game, posterior), math.inf, axis=1),
    )
