"""The finite one-step assistance game at conditions (s, b) (SPEC section 1)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ppbr.errors import GameError, LabelError

PRIOR_ATOL = 1e-9  # a prior must sum to 1 within this (SPEC section 1)


def _labels(values: Sequence[str], what: str) -> tuple[str, ...]:
    labels = tuple(values)
    if not labels:
        raise GameError(f"{what} is empty")
    for label in labels:
        if not isinstance(label, str) or not label:
            raise GameError(f"{what} has a label that is not a non-empty string: {label!r}")
    if len(set(labels)) != len(labels):
        raise GameError(f"{what} has duplicate labels: {labels}")
    return labels


def _frozen_array(values: object, what: str) -> np.ndarray:
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GameError(f"{what} is not a numeric array: {exc}") from exc
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class AssistanceGame:
    """Goals Θ, prior b, human actions A^H, robot actions A^R(a^H), Q^O and Q^H0.

    `q_team[g, h, r]` is Q^O(s, a^H_h, a^R_r; θ_g); `-inf` marks an infeasible pair and pads
    rows of `robot_actions` shorter than the longest. `q_h0[g, h]` is Q^H0(s, a^H_h; θ_g).
    """

    goals: tuple[str, ...]
    human_actions: tuple[str, ...]
    robot_actions: tuple[tuple[str, ...], ...]
    q_team: np.ndarray
    q_h0: np.ndarray
    prior: np.ndarray

    def __post_init__(self) -> None:
        goals = _labels(self.goals, "goals")
        human = _labels(self.human_actions, "human_actions")
        if isinstance(self.robot_actions, str) or len(self.robot_actions) != len(human):
            raise GameError(
                f"robot_actions needs one label tuple per human action ({len(human)}), "
                f"got {self.robot_actions!r}"
            )
        robot = tuple(
            _labels(row, f"robot_actions[{h!r}]")
            for h, row in zip(human, self.robot_actions, strict=True)
        )
        n_g, n_h, n_r = len(goals), len(human), max(len(row) for row in robot)
        q_team = _frozen_array(self.q_team, "q_team")
        q_h0 = _frozen_array(self.q_h0, "q_h0")
        prior = _frozen_array(self.prior, "prior")
        if q_team.shape != (n_g, n_h, n_r):
            raise GameError(f"q_team has shape {q_team.shape}, expected {(n_g, n_h, n_r)}")
        if q_h0.shape != (n_g, n_h):
            raise GameError(f"q_h0 has shape {q_h0.shape}, expected {(n_g, n_h)}")
        if prior.shape != (n_g,):
            raise GameError(f"prior has shape {prior.shape}, expected {(n_g,)}")
        _check_team_values(q_team, human, robot)
        if not np.all(np.isfinite(q_h0)):
            raise GameError("q_h0 must be finite (no NaN or inf): every human action is available")
        if not np.all(np.isfinite(prior)) or np.any(prior < 0):
            raise GameError(f"prior must be non-negative and finite, got {prior.tolist()}")
        if abs(float(prior.sum()) - 1.0) > PRIOR_ATOL:
            raise GameError(f"prior must sum to 1 within {PRIOR_ATOL}, sums to {prior.sum()!r}")
        for name, value in (
            ("goals", goals),
            ("human_actions", human),
            ("robot_actions", robot),
            ("q_team", q_team),
            ("q_h0", q_h0),
            ("prior", prior),
        ):
            object.__setattr__(self, name, value)

    @property
    def n_goals(self) -> int:
        """|Θ|."""
        return len(self.goals)

    @property
    def n_human(self) -> int:
        """|A^H(s)|."""
        return len(self.human_actions)

    @property
    def n_robot_max(self) -> int:
        """max over a^H of |A^R(s, a^H)| (the last axis of q_team)."""
        return int(self.q_team.shape[2])

    @property
    def feasible(self) -> np.ndarray:
        """(n_h, n_r_max) bool: the pairs (a^H, a^R) that can be played."""
        return np.isfinite(self.q_team[0])

    def with_prior(self, prior: Sequence[float] | np.ndarray) -> AssistanceGame:
        """The same game at another prior b (validated like a new game)."""
        return dataclasses.replace(self, prior=_frozen_array(prior, "prior"))

    def goal_index(self, goal: str) -> int:
        """Index of a goal label."""
        try:
            return self.goals.index(goal)
        except ValueError:
            raise LabelError(f"unknown goal {goal!r}; the game has {list(self.goals)}") from None

    def human_index(self, action: str) -> int:
        """Index of a human action label."""
        try:
            return self.human_actions.index(action)
        except ValueError:
            raise LabelError(
                f"unknown human action {action!r}; the game has {list(self.human_actions)}"
            ) from None

    def oracle_values(self) -> np.ndarray:
        """V^O(s; θ) = max over (a^H, a^R) of Q^O, shape (n_g,)."""
        return self.q_team.reshape(self.n_goals, -1).max(axis=1)


def _check_team_values(
    q_team: np.ndarray, human: tuple[str, ...], robot: tuple[tuple[str, ...], ...]
) -> None:
    """Q^O: no NaN, no +inf, pads -inf, one feasibility pattern for every goal."""
    if np.any(np.isnan(q_team)):
        raise GameError("q_team contains NaN")
    if np.any(q_team == math.inf):
        raise GameError("q_team contains +inf")
    feasible = np.isfinite(q_team)
    # Feasibility belongs to the pair (a^H, a^R), not to the goal.
    if not np.all(feasible == feasible[0]):
        raise GameError("q_team marks different pairs infeasible (-inf) for different goals")
    for h, row in enumerate(robot):
        if np.any(feasible[0, h, len(row) :]):
            raise GameError(
                f"q_team pads robot actions of human action {human[h]!r} beyond its "
                f"{len(row)} labels with finite values; pads must be -inf"
            )
        if not np.any(feasible[0, h]):
            raise GameError(f"human action {human[h]!r} has no feasible robot action")
