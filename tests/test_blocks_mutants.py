"""Tests for mutants of `ppbr.blocks` outside the action labels: the group, the lattice, the
goal library, the public DP wrapper, the memo switch and the game builder (issue 14).

Expected values are derived by hand in the comments.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

import pytest

from ppbr.blocks import (
    Action,
    Transform,
    action_by_label,
    build_game,
    canonical,
    clear_caches,
    goal,
    goal_name,
    library,
    parse_state,
    prior_vector,
    q_team,
    resolve_goals,
    robot_actions,
    rotate,
    to_canonical,
)
from ppbr.blocks.errors import GoalError, PlacementError, StructureError
from ppbr.blocks.lattice import (
    FACES,
    as_cell,
    as_structure,
    check_buildable,
    is_buildable,
    is_connected,
    neighbours,
)

T = {(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)}
L = {(0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 0)}
ONE = {(0, 0, 0)}
DOMINO = {(0, 0, 0), (1, 0, 0)}
I3 = {(0, 0, 0), (1, 0, 0), (2, 0, 0)}

# ---------------------------------------------------------------- group


@pytest.mark.parametrize(
    ("turns", "image"),
    [
        (0, (1, 2, 3)),
        (1, (-2, 1, 3)),  # (x, y) -> (-y, x)
        (2, (-1, -2, 3)),
        (3, (2, -1, 3)),
        (4, (1, 2, 3)),  # a full turn
        (5, (-2, 1, 3)),  # = one turn
        (-1, (2, -1, 3)),  # = three turns
        (-4, (1, 2, 3)),
    ],
)
def test_rotate_counts_turns_modulo_four(turns: int, image: tuple[int, int, int]) -> None:
    assert rotate((1, 2, 3), turns) == image


def test_to_canonical_of_the_empty_structure_is_the_identity() -> None:
    assert to_canonical([]) == Transform(0, 0, 0)


def test_canonical_accepts_any_iterable_of_cells() -> None:
    """A tuple of lists is an iterable of cells too (it is not hashable, so it cannot use the
    tuple memo); a list, a set and a generator as well."""
    expected = ((0, 0, 0), (0, 1, 0))  # the domino, turned to lie along y (smaller tuple)
    assert canonical(([1, 0, 0], [0, 0, 0])) == expected
    assert canonical([[5, 5, 0], [6, 5, 0]]) == expected
    assert canonical({(2, 7, 0), (2, 8, 0)}) == expected
    assert canonical(c for c in [(0, 0, 0), (-1, 0, 0)]) == expected
    assert canonical(((3, 3, 0), (4, 3, 0))) == expected


def test_canonical_memoises_tuples_only() -> None:
    """States are tuples and the episode loop asks for the same ones often: a tuple goes
    through the tuple memo (asked twice, one miss then one hit); other inputs do not."""
    memo = importlib.import_module("ppbr.blocks.group")._canonical_tuple
    clear_caches()
    canonical(((1, 0, 0), (0, 0, 0)))
    canonical(((1, 0, 0), (0, 0, 0)))
    assert (memo.cache_info().hits, memo.cache_info().misses) == (1, 1)
    clear_caches()
    canonical(frozenset({(1, 0, 0), (0, 0, 0)}))
    canonical([(1, 0, 0), (0, 0, 0)])
    canonical(([1, 0, 0], [0, 0, 0]))
    assert memo.cache_info().currsize == 0


# ---------------------------------------------------------------- lattice


def test_as_cell_accepts_three_ints_only() -> None:
    assert as_cell([1, 2, 3]) == (1, 2, 3)
    assert as_cell((4, -5, 0)) == (4, -5, 0)  # z = 0 is the table, allowed
    for bad in [(0.5, 0, 0), (0, 1.0, 0), (True, 0, 0), (0, 0, False), (1, 2), (1, 2, 3, 4)]:
        with pytest.raises(StructureError, match=r"^a cell is three integers \(x, y, z\), got "):
            as_cell(bad)
    with pytest.raises(StructureError, match=r"^cell \(0, 0, -1\) is below the table \(z < 0\)$"):
        as_cell((0, 0, -1))


def test_as_structure_names_duplicates() -> None:
    with pytest.raises(StructureError, match=r"^duplicate cells in \[\(0, 0, 0\), \(0, 0, 0\)\]$"):
        as_structure([(0, 0, 0), (0, 0, 0)])


def test_neighbours_are_the_six_faces_in_order() -> None:
    assert neighbours((1, 2, 3)) == (
        (2, 2, 3),
        (0, 2, 3),
        (1, 3, 3),
        (1, 1, 3),
        (1, 2, 4),
        (1, 2, 2),
    )
    assert len(FACES) == 6


@pytest.mark.parametrize(
    ("cells", "connected"),
    [
        (set(), True),  # empty counts as connected
        ({(0, 0, 0)}, True),
        ({(0, 0, 0), (1, 0, 0)}, True),
        ({(0, 0, 0), (2, 0, 0)}, False),  # a gap
        ({(0, 0, 0), (1, 1, 0)}, False),  # diagonal only
        ({(0, 0, 0), (1, 0, 1)}, False),  # diagonal in x-z
        ({(0, 0, 0), (0, 0, 1), (1, 0, 1)}, True),  # touching at z = 1
    ],
)
def test_is_connected(cells: set, connected: bool) -> None:
    assert is_connected(frozenset(cells)) is connected


@pytest.mark.parametrize(
    ("cells", "buildable"),
    [
        ({(0, 0, 0), (0, 0, 1)}, True),
        ({(0, 0, 1)}, False),  # connected, floating
        ({(0, 0, 0), (2, 0, 0)}, False),  # supported, not connected
        ({(0, 0, 0), (0, 0, 1), (1, 0, 1)}, False),  # an overhang
    ],
)
def test_is_buildable_needs_both(cells: set, buildable: bool) -> None:
    assert is_buildable(frozenset(cells)) is buildable


def test_check_buildable_names_the_fault() -> None:
    fine = frozenset(T)
    assert check_buildable(fine) is fine
    with pytest.raises(StructureError, match=r"^structure has unsupported cells \[\(0, 0, 1\)\]$"):
        check_buildable(frozenset({(0, 0, 1)}))
    with pytest.raises(
        StructureError, match=r"^structure is not face-connected: \[\(0, 0, 0\), \(2, 0, 0\)\]$"
    ):
        check_buildable(frozenset({(0, 0, 0), (2, 0, 0)}))
    with pytest.raises(StructureError, match=r"^goal X is not face-connected"):
        check_buildable(frozenset({(0, 0, 0), (2, 0, 0)}), "goal X")


# ---------------------------------------------------------------- library


def test_parse_state_by_name_and_by_cells() -> None:
    assert parse_state(" one ") == ((0, 0, 0),)
    assert parse_state("up") == ((0, 0, 0), (0, 0, 1))
    assert parse_state("1,0,0;0,0,0") == ((0, 0, 0), (0, 1, 0))  # the domino, along y


def test_parse_state_errors_name_the_text() -> None:
    with pytest.raises(
        StructureError,
        match=r"^state '0,0,0;a,b': 'a,b' is not a cell x,y,z; names: empty, one, up, side$",
    ):
        parse_state("0,0,0;a,b")
    with pytest.raises(StructureError, match=r"^state '0,0,0;2,0,0' is not face-connected: "):
        parse_state("0,0,0;2,0,0")
    with pytest.raises(StructureError, match=r"^state '0,0,1' has unsupported cells"):
        parse_state("0,0,1")


def test_goal_name_of_named_and_unnamed_structures() -> None:
    moved_t = {(x + 4, y - 2, z) for x, y, z in T}
    assert goal_name(moved_t) == "T"
    assert goal_name({(0, 5, 0), (0, 5, 1), (0, 5, 2), (0, 6, 0)}) == "L"  # L turned a quarter
    assert goal_name({(9, 9, 0)}) == "n1-1"  # one block: the only 1-structure, unnamed
    with pytest.raises(GoalError, match=r"^structure \(\(0, 0, 1\),\) is not gravity-buildable$"):
        goal_name({(0, 0, 1)})


def test_goal_errors() -> None:
    with pytest.raises(GoalError, match=r"^unknown goal 'zzz'; named goals: T, L, I-standing, "):
        goal("zzz")
    # a size that is not a number is an unknown goal, not a crash
    with pytest.raises(GoalError, match=r"^unknown goal 'nfoo-1'"):
        goal("nfoo-1")
    with pytest.raises(GoalError, match=r"^unknown goal 'n2-9'"):
        goal("n2-9")  # two blocks: n2-1 and n2-2 only
    assert goal("n2-1") == library(2)["n2-1"]


def test_goal_enumerates_sizes_up_to_eight_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """`n<size>-<k>` is looked up for size <= 8 (library(8) is slow to build: a stand-in
    records the sizes asked)."""
    module = importlib.import_module("ppbr.blocks.library")
    asked: list[int] = []

    def fake_library(size: int) -> dict[str, tuple]:
        asked.append(size)
        return {f"n{size}-1": ((0, 0, size),)}

    monkeypatch.setattr(module, "library", fake_library)
    assert module.goal("n8-1") == ((0, 0, 8),)
    assert asked == [8]
    with pytest.raises(GoalError, match=r"^unknown goal 'n9-1'"):
        module.goal("n9-1")
    assert asked == [8]


# ---------------------------------------------------------------- dp, caches, builder


@pytest.mark.parametrize(("gamma", "value"), [(None, 3.0), (1.0, 3.0), (0.5, 2.5), (0.0, 2.0)])
def test_q_team_public_wrapper(gamma: float | None, value: float) -> None:
    """T from one block: the human extends it to a domino (+1), the robot to a bar of three
    (+1), then the human's top on the middle completes T (+1, γ later): 2 + γ; γ = 1 by
    default. Inputs in any coordinates."""
    moved = {(x + 3, y + 3, z) for x, y, z in I3}
    args = (ONE, {(0, 0, 0), (0, 1, 0)}, moved, T)
    found = q_team(*args) if gamma is None else q_team(*args, gamma=gamma)
    assert found == pytest.approx(value, abs=1e-12)


def _memos() -> list[Callable]:
    """Every memo of the block world, listed here by hand."""
    names = {
        "ppbr.blocks.group": ("_canonical", "_canonical_tuple"),
        "ppbr.blocks.actions": ("_successors", "_actions"),
        "ppbr.blocks.reward": ("best_overlap",),
        "ppbr.blocks.dp": ("_v_team", "_v_alone"),
        "ppbr.blocks.library": ("_named", "enumerate_structures", "library", "_goal_set"),
        "ppbr.blocks.builder": ("_build",),
    }
    return [getattr(importlib.import_module(m), n) for m, fs in names.items() for n in fs]


def test_clear_caches_empties_every_memo() -> None:
    build_game(["T", "L"], ((0, 0, 0),), [0.5, 0.5])  # goals, actions, scores, DP, the game
    canonical(((0, 0, 0), (1, 0, 0)))
    library(2)  # and the enumeration beneath it
    warm = [m for m in _memos() if m.cache_info().currsize > 0]
    assert len(warm) == len(_memos())
    clear_caches()
    assert [m.cache_info().currsize for m in _memos()] == [0] * len(_memos())


def test_prior_vector_by_mapping_and_sequence() -> None:
    assert prior_vector({"L": 0.75, "T": 0.25}, ["T", "L"]) == (0.25, 0.75)
    assert prior_vector([0.25, 0.75], ["T", "L"]) == (0.25, 0.75)
    message = r"^prior \{.*\} must name exactly the goals \['T', 'L'\]$"
    with pytest.raises(GoalError, match=message.replace(".*", "'T': 1.0")):
        prior_vector({"T": 1.0}, ["T", "L"])  # missing L
    with pytest.raises(GoalError, match=message.replace(".*", "'T': 0.5, 'L': 0.5, 'X': 0.0")):
        prior_vector({"T": 0.5, "L": 0.5, "X": 0.0}, ["T", "L"])  # an extra name
    with pytest.raises(GoalError, match=r"^prior \[1.0\] needs one entry per goal \['T', 'L'\]$"):
        prior_vector([1.0], ["T", "L"])


def test_resolve_goals_from_cells_and_names() -> None:
    moved_t = {(x - 1, y + 7, z) for x, y, z in T}
    names, forms = resolve_goals([moved_t, "L"])
    assert names == ("T", "L")
    assert forms == (canonical(T), canonical(L))


def test_robot_actions_after_the_last_block_is_none_at_that_state() -> None:
    assert robot_actions(T, 4) == (Action("none", canonical(T)),)
    assert [a.label for a in robot_actions(I3, 4)] != ["none"]


def test_action_by_label_names_the_choices() -> None:
    assert action_by_label(ONE, "up").successor == ((0, 0, 0), (0, 0, 1))
    message = r"^no action 'bogus' at state \(\(0, 0, 0\),\); actions: \['side', 'up'\]$"
    with pytest.raises(PlacementError, match=message):
        action_by_label({(4, 4, 0)}, "bogus")
