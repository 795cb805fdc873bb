"""Whole symbolic episodes and sweeps: the human places first, then the robot, alternately,
until the structure has the goals' size; success iff it is the true goal (up to the group).

Seeded: an episode's draws come from `numpy.random.default_rng(seed)`, and a sweep gives
episode k of cell c the seed sequence (seed, c, k), so any cell can be rerun alone.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ppbr.blocks import Canonical, canonical, goal_set
from ppbr.policies import make_human, make_robot

MODEL_KEYS: tuple[str, ...] = ("beta_h", "beta_r", "convention", "gamma")


@dataclass(frozen=True)
class StepRecord:
    """One placement turn: who acted, on which state, what it did and what the robot believed."""

    step: int
    actor: str  # "human" or "robot"
    state_before: Canonical
    action: str | None  # label; None: the robot abstained
    state_after: Canonical
    r1_posterior: dict[str, float] | None = None  # robot turns only
    r3_posterior: dict[str, float] | None = None
    belief: dict[str, float] | None = None
    off_model: bool = False
    reason: str = ""


@dataclass(frozen=True)
class EpisodeResult:
    """The steps of one episode, the final structure and whether it is the true goal."""

    goals: tuple[str, ...]
    true_goal: str
    prior: dict[str, float]
    human: str
    robot: str
    steps: tuple[StepRecord, ...]
    final: Canonical
    built_goal: str | None  # the goal of the set the final structure is, if any
    success: bool
    abstentions: int = 0

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (cells as lists)."""
        data = asdict(self)
        data["final"] = [list(c) for c in self.final]
        for step in data["steps"]:
            step["state_before"] = [list(c) for c in step["state_before"]]
            step["state_after"] = [list(c) for c in step["state_after"]]
        return data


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
    **model: Any,
) -> EpisodeResult:
    """One seeded episode; `model` holds beta_h, beta_r, convention, gamma for both players."""
    names, forms = goal_set(goals)
    unknown = set(model) - set(MODEL_KEYS)
    if unknown:
        raise ValueError(f"unknown model option(s) {sorted(unknown)}; use {MODEL_KEYS}")
    rng = np.random.default_rng(seed)
    h_opts = {**model, **(human_options or {})}
    r_opts = {**model, **(robot_options or {})}
    if robot == "oracle":
        r_opts.setdefault("true_goal", true_goal)
    person = make_human(human, names, true_goal, **h_opts)
    helper = make_robot(robot, names, prior, **r_opts)
    initial = dict(helper.belief)
    size = len(forms[0])
    state = canonical(start)
    steps: list[StepRecord] = []
    abstained = 0
    while len(state) < size:
        before = state
        action = person.act(before, dict(helper.belief), rng)
        state = action.successor
        steps.append(StepRecord(len(steps), "human", before, action.label, state))
        if len(state) >= size:
            break
        decision = helper.respond(before, action, rng)
        after = decision.action.successor if decision.action else state
        abstained += decision.action is None
        steps.append(
            StepRecord(
                len(steps),
                "robot",
                state,
                decision.action.label if decision.action else None,
                after,
                decision.r1_posterior,
                decision.r3_posterior,
                decision.belief,
                decision.off_model,
                decision.reason,
            )
        )
        state = after
    built = next((n for n, f in zip(names, forms, strict=True) if f == state), None)
    return EpisodeResult(
        goals=names,
        true_goal=true_goal,
        prior=initial,
        human=human,
        robot=robot,
        steps=tuple(steps),
        final=state,
        built_goal=built,
        success=built == true_goal,
        abstentions=abstained,
    )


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
    """Every cell's row, in order; `workers` > 1 runs cells in worker processes."""
    if workers <= 1 or len(cell_list) < 2:
        return [run_cell(c) for c in cell_list]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(run_cell, cell_list, chunksize=max(1, len(cell_list) // workers)))
