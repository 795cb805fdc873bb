"""The level-k hierarchy H0, R1, H2, R3 (paper eqs. pi_h0, pi_r1, pi_h2, pi_r3).

Every β is in [0, inf] and `math.inf` is the exact limit. `convention` names the R1 posterior
that H2 anticipates inside Q^H2: "paper" (default) uses R1's β^H → ∞ posterior, as the paper
does; "consistent" uses the same β^H as H2. A reported R1 posterior is always at the given β^H.
"""

from __future__ import annotations

import math

import numpy as np

from ppbr.errors import ConventionError
from ppbr.game import AssistanceGame
from ppbr.logspace import boltzmann_posterior, check_beta, off_model_mask, softmax

CONVENTIONS: tuple[str, ...] = ("paper", "consistent")
LEVELS: tuple[str, ...] = ("r1", "r3")


def check_convention(convention: str) -> str:
    """The convention name, or ConventionError."""
    if convention not in CONVENTIONS:
        raise ConventionError(f"unknown convention {convention!r}; choose from {CONVENTIONS}")
    return convention


def expected_team_values(game: AssistanceGame, posterior: np.ndarray) -> np.ndarray:
    """E_{θ ~ b+(·|a^H)}[Q^O(a^H, a^R; θ)], shape (n_h, n_r_max); -inf where infeasible."""
    feasible = game.feasible
    q = np.where(feasible[None], game.q_team, 0.0)  # 0 · -inf would be NaN
    values = np.einsum("hg,ghr->hr", posterior, q)
    return np.where(feasible, values, -math.inf)


def h0_policy(game: AssistanceGame, beta_h: float) -> np.ndarray:
    """π^H0(a^H | θ) ∝ exp(β^H Q^H0), shape (n_g, n_h)."""
    return softmax(game.q_h0, check_beta(beta_h, "beta_h"), axis=1)


def r1_posterior(game: AssistanceGame, beta_h: float) -> np.ndarray:
    """b^R1+(θ | a^H): Bayes with the H0 likelihood, shape (n_h, n_g)."""
    return boltzmann_posterior(game.prior, game.q_h0, check_beta(beta_h, "beta_h"))


def r1_policy(game: AssistanceGame, beta_h: float, beta_r: float) -> np.ndarray:
    """π^R1(a^R | a^H) ∝ exp(β^R E_{b^R1+}[Q^O]), shape (n_h, n_r_max)."""
    values = expected_team_values(game, r1_posterior(game, beta_h))
    return softmax(values, check_beta(beta_r, "beta_r"), axis=1)


def h2_values(
    game: AssistanceGame, beta_h: float, beta_r: float, convention: str = "paper"
) -> np.ndarray:
    """Q^H2(a^H; θ) = E_{a^R ~ π^R1(·|a^H)}[Q^O(a^H, a^R; θ)], shape (n_g, n_h)."""
    beta_h = check_beta(beta_h, "beta_h")
    r1_beta_h = math.inf if check_convention(convention) == "paper" else beta_h
    policy = r1_policy(game, r1_beta_h, beta_r)
    q = np.where(game.feasible[None], game.q_team, 0.0)  # policy is 0 where infeasible
    return np.einsum("hr,ghr->gh", policy, q)


def h2_policy(
    game: AssistanceGame, beta_h: float, beta_r: float, convention: str = "paper"
) -> np.ndarray:
    """π^H2(a^H | θ) ∝ exp(β^H Q^H2), shape (n_g, n_h)."""
    values = h2_values(game, beta_h, beta_r, convention)
    return softmax(values, check_beta(beta_h, "beta_h"), axis=1)


def r3_posterior(
    game: AssistanceGame, beta_h: float, beta_r: float, convention: str = "paper"
) -> np.ndarray:
    """b^R3+(θ | a^H): Bayes with the H2 likelihood, shape (n_h, n_g)."""
    values = h2_values(game, beta_h, beta_r, convention)
    return boltzmann_posterior(game.prior, values, check_beta(beta_h, "beta_h"))


def r3_policy(
    game: AssistanceGame,
    beta_h: float,
    beta_r: float,
    convention: str = "paper",
    beta_r3: float = math.inf,
) -> np.ndarray:
    """π^R3(a^R | a^H) ∝ exp(β^R3 E_{b^R3+}[Q^O]); β^R3 = inf is the paper's argmax (n_h, n_r)."""
    values = expected_team_values(game, r3_posterior(game, beta_h, beta_r, convention))
    return softmax(values, check_beta(beta_r3, "beta_r3"), axis=1)


def off_model(
    game: AssistanceGame,
    level: str,
    beta_r: float = 1.0,
    convention: str = "paper",
    beta_h: float = math.inf,
) -> np.ndarray:
    """(n_h,) bool: a^H is optimal for no goal in supp(b) under the model `level` observes.

    "r1" observes H0 (Q^H0); "r3" observes H2 (Q^H2 at β^H, β^R, convention). Such an action
    has likelihood → 0 under every goal as β^H → ∞.
    """
    if level == "r1":
        values = game.q_h0
    elif level == "r3":
        values = h2_values(game, beta_h, beta_r, convention)
    else:
        raise ConventionError(f"unknown level {level!r}; choose from {LEVELS}")
    return off_model_mask(game.prior, values)
