"""The cells of a sweep: the cross product goal set × true goal × prior × human × robot.

Episode k of cell c draws its policies from the seed sequence (seed, c, k), so any cell can be
rerun alone, in either world.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ppbr.blocks import Canonical, canonical, goal_set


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
