"""The ±1 placement reward, the paper's reward matrices, and DP against brute force."""

from __future__ import annotations

import functools
import itertools
import math

import pytest

from ppbr.blocks import (
    actions,
    build_game,
    canonical,
    enumerate_structures,
    goal,
    library,
    parse_state,
    placement_reward,
    q_alone,
    score,
    v_alone,
    v_team,
)
from ppbr.blocks.errors import BlocksError, GoalError


def test_every_placement_reward_is_plus_or_minus_one():
    for state in enumerate_structures(3):
        for g in library(4).values():
            for a in actions(state):
                assert placement_reward(state, a.successor, g) in (1, -1)


def test_score_of_the_goal_itself_and_of_a_wrong_block():
    t = goal("T")
    assert score(t, t) == 4
    assert score(parse_state("up"), t) == 2
    assert score(canonical({(0, 0, 0), (0, 0, 1), (0, 0, 2)}), t) == 1  # T is 2 high


def test_reward_matrices_of_the_running_example():
    """SPEC §2: R_T = [[2, 0], [0, −2]], R_L = [[0, 2], [2, 0]] over the robot's best
    `side` / `up` follow-ups; at `up` the episode ends after the robot, so γ does not matter."""
    for gamma in (0.0, 1.0):
        game = build_game(["T", "L"], parse_state("up"), [0.5, 0.5], gamma=gamma)
        assert game.human_actions == ("side", "up")
        side, up = 0, 1
        best = {}
        for h, human in enumerate(game.human_actions):
            for r, label in enumerate(game.robot_actions[h]):
                kind = label.split("@")[0]
                for g in range(2):
                    key = (g, human, kind)
                    best[key] = max(best.get(key, -99), game.q_team[g, h, r])
        r_t = [[best[(0, a, k)] for k in ("side", "up")] for a in ("side", "up")]
        r_l = [[best[(1, a, k)] for k in ("side", "up")] for a in ("side", "up")]
        assert r_t == [[2, 0], [0, -2]]
        assert r_l == [[0, 2], [2, 0]]
        assert game.q_h0[:, side].tolist() == ([2.0, 2.0] if gamma else [1.0, 1.0])
        assert game.q_h0[:, up].tolist() == ([0.0, 2.0] if gamma else [-1.0, 1.0])


# --- an independent brute force over raw cells ---------------------------------------------
# Nothing below uses ppbr.blocks' actions, placements, canonical forms or score: raw cells,
# placements by SPEC §2 (supported, face-adjacent; the first block at the origin, WLOG by
# translation), the reward from its definition, values by exhaustive search over every play
# (memoised on the raw cell set only).

RawCell = tuple[int, int, int]


@functools.cache
def _raw_score(structure: frozenset[RawCell], goal_cells: tuple[RawCell, ...]) -> int:
    """max over rotations by 90° about z and integer translations of |S ∩ σg| − |S \\ σg|."""
    best = -len(structure)  # a translation that misses S entirely
    rotated = list(goal_cells)
    for _ in range(4):
        rotated = [(-y, x, z) for x, y, z in rotated]
        for sx, sy, sz in structure:
            for qx, qy, qz in rotated:
                if sz != qz:
                    continue
                image = {(x + sx - qx, y + sy - qy, z) for x, y, z in rotated}
                overlap = len(structure & image)
                best = max(best, overlap - (len(structure) - overlap))
    return best


def _raw_placements(structure: frozenset[RawCell]) -> list[RawCell]:
    if not structure:
        return [(0, 0, 0)]
    found = set()
    for x, y, z in structure:
        for dx, dy, dz in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)):
            cell = (x + dx, y + dy, z + dz)
            supported = cell[2] == 0 or (cell[0], cell[1], cell[2] - 1) in structure
            if cell[2] >= 0 and cell not in structure and supported:
                found.add(cell)
    return sorted(found)


@functools.cache
def _raw_team(structure: frozenset[RawCell], g: tuple[RawCell, ...], gamma: float) -> float:
    """Best discounted return of human-then-robot rounds until |S| = |g| (robot: no move
    once the human placed the last block)."""
    if len(structure) >= len(g):
        return 0.0
    base = _raw_score(structure, g)
    best = -math.inf
    for human in _raw_placements(structure):
        after_h = structure | {human}
        r_h = _raw_score(after_h, g) - base
        if len(after_h) >= len(g):
            best = max(best, r_h)
            continue
        for robot in _raw_placements(after_h):
            after_r = after_h | {robot}
            r_r = _raw_score(after_r, g) - _raw_score(after_h, g)
            best = max(best, r_h + r_r + gamma * _raw_team(after_r, g, gamma))
    return best


@functools.cache
def _raw_alone(structure: frozenset[RawCell], g: tuple[RawCell, ...], gamma: float) -> float:
    if len(structure) >= len(g):
        return 0.0
    base = _raw_score(structure, g)
    return max(
        _raw_score(structure | {c}, g) - base + gamma * _raw_alone(structure | {c}, g, gamma)
        for c in _raw_placements(structure)
    )


RAW_GOALS: dict[str, tuple[RawCell, ...]] = {
    "T": ((0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)),
    "L": ((0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 0)),
    "O-flat": ((0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)),
    "V-upright": ((0, 0, 0), (1, 0, 0), (0, 0, 1)),
}
RAW_STATES: tuple[tuple[RawCell, ...], ...] = (
    (),
    ((0, 0, 0),),
    ((0, 0, 0), (0, 0, 1)),
    ((0, 0, 0), (1, 0, 0)),
    ((0, 0, 0), (1, 0, 0), (0, 1, 0)),
    ((0, 0, 0), (1, 0, 0), (1, 0, 1)),
    ((0, 0, 0), (0, 0, 1), (0, 0, 2)),
)


def test_raw_score_from_its_definition() -> None:
    t = RAW_GOALS["T"]
    assert _raw_score(frozenset(t), t) == 4
    assert _raw_score(frozenset({(5, 5, 0), (5, 5, 1)}), t) == 2  # the middle column of T
    assert _raw_score(frozenset({(0, 0, 0), (0, 0, 1), (0, 0, 2)}), t) == 1  # T is 2 high
    assert _raw_score(frozenset({(0, 0, 1)}), t) == 1


@pytest.mark.parametrize("gamma", [0.0, 0.5, 1.0])
def test_dp_values_match_a_raw_cell_brute_force(gamma: float) -> None:
    checked = 0
    for name, cells in RAW_GOALS.items():
        for state in RAW_STATES:
            if len(state) >= len(cells):
                continue
            raw = frozenset(state)
            assert v_team(state, goal(name), gamma) == pytest.approx(
                _raw_team(raw, cells, gamma), abs=1e-12
            ), (name, state)
            assert v_alone(state, goal(name), gamma) == pytest.approx(
                _raw_alone(raw, cells, gamma), abs=1e-12
            ), (name, state)
            checked += 1
    assert checked == 3 * 7 + 4


def test_q_alone_matches_the_raw_brute_force_for_every_action() -> None:
    g = RAW_GOALS["T"]
    one = frozenset({(0, 0, 0)})
    raw_values = sorted(
        _raw_score(one | {c}, g) - _raw_score(one, g) + _raw_alone(one | {c}, g, 1.0)
        for c in _raw_placements(one)
    )
    dp_values = sorted(q_alone([(0, 0, 0)], a.successor, goal("T")) for a in actions(one))
    # Raw placements realise every quotient action (several may realise the same one).
    assert len(dp_values) >= 2
    assert sorted(set(raw_values)) == sorted(set(dp_values))
    assert max(raw_values) == v_alone([(0, 0, 0)], goal("T")) == 3


def test_odd_goal_size_gives_the_robot_a_single_none_action():
    game = build_game(["I3-lying", "V-upright"], parse_state("side"), [0.5, 0.5])
    assert all(row == ("none",) for row in game.robot_actions)
    assert game.q_team.shape[2] == 1


def test_builder_errors_name_the_bad_value():
    with pytest.raises(GoalError, match="one size"):
        build_game(["T", "I3-lying"], (), [0.5, 0.5])
    with pytest.raises(GoalError, match="unknown goal 'Q'"):
        build_game(["T", "Q"], (), [0.5, 0.5])
    with pytest.raises(BlocksError, match="already has"):
        build_game(["T", "L"], goal("T"), [0.5, 0.5])
    with pytest.raises(BlocksError, match="gamma"):
        build_game(["T", "L"], (), [0.5, 0.5], gamma=2.0)


def test_games_are_cached_per_key():
    a = build_game(["T", "L"], parse_state("up"), [0.3, 0.7])
    b = build_game(["T", "L"], [(5, 5, 0), (5, 5, 1)], {"T": 0.3, "L": 0.7})
    assert a is b
    assert list(itertools.islice(iter(a.goals), 2)) == ["T", "L"]
