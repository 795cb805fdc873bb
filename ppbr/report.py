"""A JSON-able summary of the analysis of any AssistanceGame (used by `ppbr-sim analyze`)."""

from __future__ import annotations

import math

import numpy as np

from ppbr.analysis import action_separable, ioc_ceiling, leverage_from_sets, optimal_sets, ppbr
from ppbr.game import AssistanceGame
from ppbr.levels import (
    check_convention,
    h2_values,
    off_model,
    r1_posterior,
    r3_policy,
    r3_posterior,
)
from ppbr.logspace import check_beta


def beta_json(beta: float) -> float | str:
    """β for JSON: the string "inf" for math.inf (JSON has no infinity)."""
    return "inf" if beta == math.inf else float(beta)


def _by_action(game: AssistanceGame, rows: np.ndarray) -> dict[str, dict[str, float]]:
    """(n_h, n_g) posterior rows -> {action: {goal: p}}."""
    return {
        a: {g: float(p) for g, p in zip(game.goals, row, strict=True)}
        for a, row in zip(game.human_actions, rows, strict=True)
    }


def _sets(sets: dict[str, frozenset[str]], game: AssistanceGame) -> dict[str, list[str]]:
    """Sets of human actions as lists in the game's action order."""
    return {g: [a for a in game.human_actions if a in sets[g]] for g in game.goals}


def analysis_report(
    game: AssistanceGame,
    beta_r: float = 1.0,
    beta_h: float = math.inf,
    convention: str = "paper",
) -> dict[str, object]:
    """H0-optimal sets, IOC ceilings, H2-optimal sets, leverage, separability, posteriors.

    `h2_optimal`, `leverage` and `action_separable` use Q^H2 at the given β^H, β^R and
    convention (at the defaults this is exactly Algorithm 1); `algorithm1` is always the
    β^H → ∞ result at β^R, and None where Algorithm 1 is undefined (β^R = 0 or inf).
    Posteriors are after each observed action at the given β^H.
    """
    beta_r = check_beta(beta_r, "beta_r")
    beta_h = check_beta(beta_h, "beta_h")
    check_convention(convention)
    q_h2 = h2_values(game, beta_h, beta_r, convention)
    h2_sets = optimal_sets(game, q_h2)
    leverage = leverage_from_sets(h2_sets)
    limit = ppbr(game, beta_r) if 0.0 < beta_r < math.inf else None
    off_r3 = off_model(game, "r3", beta_r, convention, beta_h)
    off_r1 = off_model(game, "r1")
    policy = r3_policy(game, beta_h, beta_r, convention)
    return {
        "goals": list(game.goals),
        "actions": list(game.human_actions),
        "robot_actions": dict(zip(game.human_actions, map(list, game.robot_actions), strict=True)),
        "prior": {g: float(p) for g, p in zip(game.goals, game.prior, strict=True)},
        "beta_h": beta_json(beta_h),
        "beta_r": beta_json(beta_r),
        "convention": convention,
        "oracle_value": dict(zip(game.goals, map(float, game.oracle_values()), strict=True)),
        "h0_optimal": _sets(optimal_sets(game, game.q_h0), game),
        "ioc_ceiling": _by_action(game, ioc_ceiling(game)),
        "r1_posterior": _by_action(game, r1_posterior(game, beta_h)),
        "h2_values": {
            g: {a: float(v) for a, v in zip(game.human_actions, row, strict=True)}
            for g, row in zip(game.goals, q_h2, strict=True)
        },
        "h2_optimal": _sets(h2_sets, game),
        "leverage": _sets(leverage, game),
        "action_separable": action_separable(game, leverage),
        "algorithm1": None
        if limit is None
        else {"action_separable": limit.action_separable, "leverage": _sets(limit.leverage, game)},
        "r3_posterior": _by_action(game, r3_posterior(game, beta_h, beta_r, convention)),
        "r3_policy": {
            a: {r: float(p) for r, p in zip(labels, row, strict=False)}
            for a, labels, row in zip(game.human_actions, game.robot_actions, policy, strict=True)
        },
        "off_model": {a: bool(f) for a, f in zip(game.human_actions, off_r3, strict=True)},
        "off_model_r1": {a: bool(f) for a, f in zip(game.human_actions, off_r1, strict=True)},
    }
