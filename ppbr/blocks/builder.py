"""The one-step assistance game of the block world at any (goals, state, prior).

Human actions are A(s); robot actions after a^H are A(s^H), or the single `none` when a^H
placed the goal's last block. Q^O and Q^H0 come from the exact DP of `ppbr.blocks.dp`.
Games are cached per (goals, state, prior, γ): an episode revisits the same keys often.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from functools import lru_cache

import numpy as np

from ppbr.blocks.actions import NONE_LABEL, Action, _actions
from ppbr.blocks.dp import _gamma, _q_alone, _q_team, robot_successors
from ppbr.blocks.errors import BlocksError, GoalError
from ppbr.blocks.group import Canonical, canonical
from ppbr.blocks.library import goal_name, goal_set
from ppbr.game import AssistanceGame

GoalSpec = str | Iterable[Iterable[int]]


def resolve_goals(goals: Sequence[GoalSpec]) -> tuple[tuple[str, ...], tuple[Canonical, ...]]:
    """Goal names and canonical forms from names or cell collections."""
    names = [g if isinstance(g, str) else goal_name(g) for g in goals]
    return goal_set(names)


def prior_vector(prior: Sequence[float] | Mapping[str, float], names: Sequence[str]) -> tuple:
    """The prior as a tuple in goal order (a mapping must name every goal)."""
    if isinstance(prior, Mapping):
        missing = [n for n in names if n not in prior]
        extra = [k for k in prior if k not in names]
        if missing or extra:
            raise GoalError(f"prior {dict(prior)} must name exactly the goals {list(names)}")
        return tuple(float(prior[n]) for n in names)
    values = tuple(float(p) for p in prior)
    if len(values) != len(names):
        raise GoalError(f"prior {list(values)} needs one entry per goal {list(names)}")
    return values


def robot_actions(after_human: Iterable[Iterable[int]], size: int) -> tuple[Action, ...]:
    """A^R after the human's placement: A(s^H), or `none` (no move) when s^H has `size` blocks."""
    state = canonical(after_human)
    if len(state) >= size:
        return (Action(NONE_LABEL, state),)
    return _actions(state)


def build_game(
    goals: Sequence[GoalSpec],
    state: Iterable[Iterable[int]],
    prior: Sequence[float] | Mapping[str, float],
    gamma: float = 1.0,
) -> AssistanceGame:
    """The assistance game at (s, b): goals by name (or cells), s in any coordinates."""
    names, forms = resolve_goals(goals)
    return _build(names, forms, canonical(state), prior_vector(prior, names), _gamma(gamma))


@lru_cache(maxsize=1 << 14)
def _build(
    names: tuple[str, ...],
    forms: tuple[Canonical, ...],
    state: Canonical,
    prior: tuple[float, ...],
    gamma: float,
) -> AssistanceGame:
    size = len(forms[0])
    if len(state) >= size:
        raise BlocksError(f"state {state} already has the goals' {size} blocks: nothing to play")
    human = _actions(state)
    follow = [robot_successors(a.successor, size) for a in human]
    labels = [tuple(a.label for a in robot_actions(a.successor, size)) for a in human]
    width = max(len(row) for row in follow)
    q_team = np.full((len(forms), len(human), width), -math.inf)
    q_h0 = np.empty((len(forms), len(human)))
    for g, form in enumerate(forms):
        for h, action in enumerate(human):
            q_h0[g, h] = _q_alone(state, action.successor, form, gamma)
            for r, after in enumerate(follow[h]):
                q_team[g, h, r] = _q_team(state, action.successor, after, form, gamma)
    return AssistanceGame(
        goals=names,
        human_actions=tuple(a.label for a in human),
        robot_actions=tuple(labels),
        q_team=q_team,
        q_h0=q_h0,
        prior=np.array(prior),
    )
