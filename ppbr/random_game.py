"""Random finite assistance games, for property tests and the core benchmark."""

from __future__ import annotations

import math

import numpy as np

from ppbr.game import AssistanceGame


def random_game(
    rng: np.random.Generator,
    n_goals: int,
    n_human: int,
    n_robot: int,
    *,
    levels: int = 3,
    ragged: bool = False,
    sparse_prior: bool = False,
) -> AssistanceGame:
    """Values drawn from the integers −levels..levels, so ties (and argmax sets) are exact.

    `ragged` gives each human action between 1 and n_robot robot actions (pads -inf);
    `sparse_prior` may put zero prior on some goals (never on all).
    """
    sizes = rng.integers(1, n_robot + 1, size=n_human) if ragged else np.full(n_human, n_robot)
    q_team = rng.integers(-levels, levels + 1, size=(n_goals, n_human, n_robot)).astype(float)
    for h, size in enumerate(sizes):
        q_team[:, h, size:] = -math.inf
    q_team = q_team[:, :, : int(sizes.max())]  # the last axis is as long as the longest row
    q_h0 = rng.integers(-levels, levels + 1, size=(n_goals, n_human)).astype(float)
    prior = rng.dirichlet(np.ones(n_goals))
    if sparse_prior and n_goals > 1:
        prior[rng.random(n_goals) < 0.3] = 0.0
        if prior.sum() == 0.0:
            prior[rng.integers(n_goals)] = 1.0
        prior = prior / prior.sum()
    return AssistanceGame(
        goals=tuple(f"g{i}" for i in range(n_goals)),
        human_actions=tuple(f"h{i}" for i in range(n_human)),
        robot_actions=tuple(tuple(f"r{i}" for i in range(int(s))) for s in sizes),
        q_team=q_team,
        q_h0=q_h0,
        prior=prior,
    )
