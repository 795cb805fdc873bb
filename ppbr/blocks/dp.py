"""Exact dynamic programming for the oracle team and for the human alone (SPEC §2).

Rounds: from a state with the human to move, the human places, then the robot places, until
the structure has N = |goal| blocks. If the human's block is the N-th the robot's only action
is `none` (reward 0). With r the placement reward and γ the discount per round,

  Q^O(s, a^H, a^R; g) = r(s, a^H) + r(s^H, a^R) + γ V^O(s^HR; g),
  V^O(s; g) = max over (a^H, a^R) of Q^O, and 0 once |s| ≥ N.

The solipsistic human places every remaining block alone, one placement per time step:

  Q^H0(s, a^H; g) = r(s, a^H) + γ V^H0(s^H; g),  V^H0(s; g) = max_a Q^H0, 0 once |s| ≥ N.

Values depend only on canonical states, so every function is memoised on them.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache

from ppbr.blocks.actions import _actions
from ppbr.blocks.errors import BlocksError
from ppbr.blocks.group import Canonical, canonical
from ppbr.blocks.reward import best_overlap

Cells = Iterable[Iterable[int]]


def _gamma(gamma: float) -> float:
    value = float(gamma)
    if not 0.0 <= value <= 1.0:
        raise BlocksError(f"gamma must be in [0, 1], got {gamma!r}")
    return value


def _reward(before: Canonical, after: Canonical, goal: Canonical) -> int:
    # score(S; g) = 2 max|S ∩ σg| − |S| on forms already canonical (no re-validation)
    gained = best_overlap(after, goal) - best_overlap(before, goal)
    return 2 * gained - (len(after) - len(before))


def robot_successors(after_human: Canonical, size: int) -> tuple[Canonical, ...]:
    """The robot's successor states after the human's placement; itself alone (`none`) at N."""
    if len(after_human) >= size:
        return (after_human,)
    return tuple(a.successor for a in _actions(after_human))


@lru_cache(maxsize=1 << 18)
def _v_team(state: Canonical, goal: Canonical, gamma: float) -> float:
    if len(state) >= len(goal):
        return 0.0
    return max(
        _q_team(state, a.successor, robot, goal, gamma)
        for a in _actions(state)
        for robot in robot_successors(a.successor, len(goal))
    )


def _q_team(
    state: Canonical, after_h: Canonical, after_r: Canonical, goal: Canonical, gamma: float
) -> float:
    reward = _reward(state, after_h, goal) + _reward(after_h, after_r, goal)
    return reward + gamma * _v_team(after_r, goal, gamma)


@lru_cache(maxsize=1 << 18)
def _v_alone(state: Canonical, goal: Canonical, gamma: float) -> float:
    if len(state) >= len(goal):
        return 0.0
    return max(_q_alone(state, a.successor, goal, gamma) for a in _actions(state))


def _q_alone(state: Canonical, after_h: Canonical, goal: Canonical, gamma: float) -> float:
    return _reward(state, after_h, goal) + gamma * _v_alone(after_h, goal, gamma)


def v_team(state: Cells, goal: Cells, gamma: float = 1.0) -> float:
    """V^O(s; g): the best team return from s with the human to move."""
    return _v_team(canonical(state), canonical(goal), _gamma(gamma))


def q_team(
    state: Cells,
    after_human: Cells,
    after_robot: Cells,
    goal: Cells,
    gamma: float = 1.0,
) -> float:
    """Q^O(s, a^H, a^R; g), the actions given by their successor states."""
    return _q_team(
        canonical(state),
        canonical(after_human),
        canonical(after_robot),
        canonical(goal),
        _gamma(gamma),
    )


def v_alone(state: Cells, goal: Cells, gamma: float = 1.0) -> float:
    """V^H0(s; g): the best return of the human placing every remaining block alone."""
    return _v_alone(canonical(state), canonical(goal), _gamma(gamma))


def q_alone(
    state: Cells,
    after_human: Cells,
    goal: Cells,
    gamma: float = 1.0,
) -> float:
    """Q^H0(s, a^H; g), the action given by its successor state."""
    return _q_alone(canonical(state), canonical(after_human), canonical(goal), _gamma(gamma))
