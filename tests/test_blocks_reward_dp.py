"""The ±1 placement reward, the paper's reward matrices, and DP against brute force."""

from __future__ import annotations

import itertools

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
from ppbr.blocks.builder import robot_actions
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


def _brute_team(state, g, gamma, size):
    """Every alternating human/robot play sequence, best discounted return (no memo)."""
    if len(state) >= size:
        return 0.0
    best = -1e9
    for a in actions(state):
        r_h = score(a.successor, g) - score(state, g)
        for b in robot_actions(a.successor, size):
            r_r = score(b.successor, g) - score(a.successor, g)
            best = max(best, r_h + r_r + gamma * _brute_team(b.successor, g, gamma, size))
    return best


def _brute_alone(state, g, gamma, size):
    if len(state) >= size:
        return 0.0
    return max(
        score(a.successor, g) - score(state, g) + gamma * _brute_alone(a.successor, g, gamma, size)
        for a in actions(state)
    )


@pytest.mark.parametrize("gamma", [0.0, 0.5, 1.0])
def test_dp_values_match_brute_force_enumeration(gamma):
    goals = [goal("T"), goal("L"), goal("O-flat"), goal("I3-lying"), goal("V-upright")]
    for g in goals:
        for n in range(len(g)):
            for state in enumerate_structures(n):
                assert v_team(state, g, gamma) == pytest.approx(
                    _brute_team(state, g, gamma, len(g))
                )
                assert v_alone(state, g, gamma) == pytest.approx(
                    _brute_alone(state, g, gamma, len(g))
                )


def test_goals_are_reachable_so_the_oracle_value_is_the_goal_size():
    for name, g in library(4).items():
        assert v_team((), g) == 4, name
        assert v_alone((), g) == 4, name


def test_brute_force_over_explicit_placement_orders_agrees_with_v_alone():
    # Independent of the quotient: try every sequence of raw cells from `one`.
    from ppbr.blocks.lattice import placements

    g = goal("T")

    def best(structure, left):
        if not left:
            return 0
        return max(
            score(structure | {c}, g) - score(structure, g) + best(structure | {c}, left - 1)
            for c in placements(structure)
        )

    assert best(frozenset({(0, 0, 0)}), 3) == v_alone([(0, 0, 0)], g)
    for a in actions([(0, 0, 0)]):
        assert q_alone([(0, 0, 0)], a.successor, g) == 1 + best(frozenset(a.successor), 2)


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
