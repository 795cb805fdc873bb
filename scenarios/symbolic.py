"""Symbolic episodes and sweeps, played by the one turn loop (`scenarios.loop`) in the
symbolic world; success iff the final structure is the true goal (up to the group).

Seeded: an episode's draws come from `numpy.random.default_rng(seed)`, and a sweep gives
episode k of cell c the seed sequence (seed, c, k), so any cell can be rerun alone.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ppbr.blocks import canonical, goal_set, prior_vector
from scenarios.loop import play
from scenarios.records import EpisodeResult, EpisodeSetup
from scenarios.worlds import SymbolicWorld, TurnWorld


def prior_for(goals: Sequence[str], first: float) -> dict[str, float]:
    """b(first goal) = p; the other goals share 1 − p equally."""
    if not 0.0 <= first <= 1.0 or math.isnan(first):
        raise ValueError(f"prior {first!r} of the first goal must be in [0, 1]")
    rest = (1.0 - first) / (len(goals) - 1)
    return {g: (first if i == 0 else rest) for i, g in enumerate(goals)}


def run_episode(
    goals: Sequence[str],
    true_goal: str,
    prior: Mapping[str, float] | Sequence[float],
    human: str = "h2",
    robot: str = "ppbr",
    seed: int | Sequence[int] = 0,
    start: Sequence[Sequence[int]] = (),
    human_options: Mapping[str, Any] | None = None,
    robot_options: Mapping[str, Any] | None = None,
    world: TurnWorld | None = None,
    **model: Any,
) -> EpisodeResult:
    """One seeded episode in the symbolic world (or `world`), through the one turn loop;
    `model` holds beta_h, beta_r, convention, gamma for both players."""
    names, _ = goal_set(goals)
    belief = dict(zip(names, prior_vector(prior, names), strict=True))
    setup = EpisodeSetup(
        goals=names,
        true_goal=true_goal,
        prior=belief,
        human=human,
        robot=robot,
        model=model,
        human_options=dict(human_options or {}),
        robot_options=dict(robot_options or {}),
        start=canonical(start),
    )
    return play(setup, world or SymbolicWorld(), seed=seed, strict=True)
