"""Symbolic episodes and sweeps, played by the one turn loop (`scenarios.loop`) in the
symbolic world; success iff the final structure is the true goal (up to the group).

Seeded: an episode's draws come from `numpy.random.default_rng(seed)`, and a sweep gives
episode k of cell c the seed sequence (seed, c, k), so any cell can be rerun alone.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ppbr.blocks import Canonical, canonical, goal_set, prior_vector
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


@dataclass(frozen=True)
class SweepCell:
    """One cell of the cross product: every episode shares these settings."""

    goals: tuple[str, ...]
    true_goal: str
    prior: float  # of the first named goal
    human: str
    robot: str
    episodes: int
    index: int
    seed: int
    start: Canonical = ()
    model: dict[str, Any] = field(default_factory=dict)
    robot_options: dict[str, Any] = field(default_factory=dict)  # e.g. prefer


def cells(
    goal_sets: Sequence[Sequence[str]],
    priors: Sequence[float],
    humans: Sequence[str],
    robots: Sequence[str],
    episodes: int,
    seed: int = 0,
    true_goals: Sequence[str] | None = None,
    start: Sequence[Sequence[int]] = (),
    model: Mapping[str, Any] | None = None,
    robot_options: Mapping[str, Any] | None = None,
) -> list[SweepCell]:
    """The cross product (goal set × true goal × prior × human × robot), in that order;
    `model` goes to both players, `robot_options` (e.g. prefer) to the robot alone."""
    found: list[SweepCell] = []
    for goals in goal_sets:
        names, _ = goal_set(goals)
        truths = [g for g in names if true_goals is None or g in true_goals]
        for truth, p, h, r in itertools.product(truths, priors, humans, robots):
            found.append(
                SweepCell(
                    names,
                    truth,
                    float(p),
                    h,
                    r,
                    episodes,
                    len(found),
                    seed,
                    canonical(start),
                    dict(model or {}),
                    dict(robot_options or {}),
                )
            )
    return found


def run_cell(cell: SweepCell) -> dict[str, Any]:
    """Success rate of one cell's episodes (and how many episodes had an abstention)."""
    prior = prior_for(cell.goals, cell.prior)
    wins = abstain = 0
    for k in range(cell.episodes):
        result = run_episode(
            cell.goals,
            cell.true_goal,
            prior,
            cell.human,
            cell.robot,
            seed=(cell.seed, cell.index, k),
            start=cell.start,
            robot_options=cell.robot_options,
            **cell.model,
        )
        wins += result.success
        abstain += result.abstentions > 0
    return {
        "goals": list(cell.goals),
        "true_goal": cell.true_goal,
        "prior": cell.prior,
        "human": cell.human,
        "robot": cell.robot,
        "episodes": cell.episodes,
        "success_rate": wins / cell.episodes if cell.episodes else math.nan,
        "abstained": abstain,
    }


def sweep(cell_list: Sequence[SweepCell], workers: int = 1) -> list[dict[str, Any]]:
    """Every cell's row, in order; `workers` > 1 runs batches of episodes in worker processes
    (`scenarios.sweeps`: the engine `ppbr-sim sweep` uses). An episode that raises is counted
    in its row's `errors` and left out of its success rate."""
    from scenarios.sweeps import engine
    from scenarios.sweeps.backends import make_backend
    from scenarios.sweeps.jobs import jobs_of_cells
    from scenarios.sweeps.summary import symbolic_result

    lines: list[dict[str, Any]] = []
    backend = make_backend("pool", workers, "symbolic", None, None, True)
    engine.run(jobs_of_cells(cell_list, "symbolic"), backend, None, None, lines)
    return symbolic_result(lines)["rows"]
