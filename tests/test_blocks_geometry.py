"""Lattice, support rule, the group's canonical form, quotient actions and their labels."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ppbr.blocks import (
    Transform,
    actions,
    canonical,
    enumerate_structures,
    is_buildable,
    library,
    parse_state,
    placements,
    realizing_cells,
    successors,
    to_canonical,
)
from ppbr.blocks.errors import StructureError
from ppbr.blocks.group import rotate
from ppbr.blocks.lattice import as_structure, is_supported

T = {(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)}
L = {(0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 0)}
J = {(0, 0, 0), (0, 0, 1), (0, 0, 2), (-1, 0, 0)}  # L rotated by 180° about z
FLAT_L = {(0, 0, 0), (1, 0, 0), (2, 0, 0), (2, 1, 0)}
FLAT_J = {(0, 0, 0), (1, 0, 0), (2, 0, 0), (2, -1, 0)}


def _random_structure(rng: random.Random, size: int) -> frozenset:
    structure: frozenset = frozenset()
    for _ in range(size):
        structure = structure | {rng.choice(placements(structure))}
    return structure


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    size=st.integers(1, 6),
    turns=st.integers(0, 3),
    dx=st.integers(-20, 20),
    dy=st.integers(-20, 20),
)
def test_canonical_form_is_invariant_under_random_group_elements(seed, size, turns, dx, dy):
    structure = _random_structure(random.Random(seed), size)
    moved = Transform(turns, dx, dy).apply_all(structure)
    assert canonical(moved) == canonical(structure)
    sigma = to_canonical(moved)
    assert tuple(sorted(sigma.apply_all(moved))) == canonical(structure)


def test_canonical_form_is_normalised_sorted_and_minimal():
    form = canonical(T)
    assert form == tuple(sorted(form))
    assert min(c[0] for c in form) == 0 and min(c[1] for c in form) == 0
    # z is never translated: a structure on the table keeps z = 0 cells
    assert min(c[2] for c in form) == 0
    # no other rotation gives a smaller tuple
    for k in range(4):
        rotated = [rotate(c, k) for c in form]
        mx, my = min(c[0] for c in rotated), min(c[1] for c in rotated)
        assert form <= tuple(sorted((x - mx, y - my, z) for x, y, z in rotated))


def test_upright_l_equals_j_but_flat_l_and_j_differ():
    assert canonical(L) == canonical(J)  # 180° about the vertical axis
    assert canonical(FLAT_L) != canonical(FLAT_J)  # a mirror image: no flips in the group
    assert canonical(T) != canonical(L)


def test_support_rule_and_placements():
    up = frozenset({(0, 0, 0), (0, 0, 1)})
    assert is_supported((0, 0, 2), up) and not is_supported((1, 0, 1), up)
    cells = placements(up)
    assert (0, 0, 2) in cells and (1, 0, 1) not in cells and (0, 0, -1) not in cells
    assert sorted(cells) == [(-1, 0, 0), (0, -1, 0), (0, 0, 2), (0, 1, 0), (1, 0, 0)]
    assert placements(frozenset()) == ((0, 0, 0),)


def test_invalid_cells_are_rejected():
    with pytest.raises(StructureError, match="below the table"):
        as_structure([(0, 0, -1)])
    with pytest.raises(StructureError, match="unsupported"):
        parse_state("0,0,0;1,0,1")
    with pytest.raises(StructureError, match="three integers"):
        parse_state("0,0")


@pytest.mark.parametrize(
    ("state", "labels"),
    [
        ("empty", ["place"]),
        ("one", ["side", "up"]),
        ("up", ["side", "up"]),
        ("side", ["side@corner", "side@inline", "up"]),
    ],
)
def test_action_labels_at_the_paper_states(state, labels):
    assert [a.label for a in actions(parse_state(state))] == labels


def test_up_and_side_actions_produce_the_expected_successors():
    up = {a.label: a.successor for a in actions(parse_state("up"))}
    assert up["up"] == canonical({(0, 0, 0), (0, 0, 1), (0, 0, 2)})
    assert up["side"] == canonical({(0, 0, 0), (0, 0, 1), (1, 0, 0)})


def test_labels_are_unique_and_stable_on_every_state_up_to_five_blocks():
    for size in range(5):
        for state in enumerate_structures(size):
            found = actions(state)
            labels = [a.label for a in found]
            assert len(set(labels)) == len(labels), (state, labels)
            assert len({a.successor for a in found}) == len(found)
            # moving the state by a group element changes nothing
            moved = Transform(1, 5, -3).apply_all(state)
            assert actions(moved) == found


def test_realizing_cells_are_exactly_the_cells_that_give_the_successor():
    state = {(3, 4, 0), (3, 4, 1)}  # `up`, not at the origin
    for action in actions(state):
        cells = realizing_cells(state, action.successor)
        expected = [
            c
            for c in placements(frozenset(state))
            if canonical(set(state) | {c}) == action.successor
        ]
        assert cells == sorted(expected) and cells
    side = [a for a in actions(state) if a.label == "side"][0]
    assert sorted(realizing_cells(state, side.successor)) == [
        (2, 4, 0),
        (3, 3, 0),
        (3, 5, 0),
        (4, 4, 0),
    ]
    assert realizing_cells(state, canonical(T)) == []
    assert sum(len(v) for v in successors(state).values()) == len(placements(frozenset(state)))


def test_structure_counts_under_the_spec_rules():
    # n = 4: 1 column + 2 on a domino + 2 on a straight tromino + 3 on a bent tromino
    # (corner raised, or one of two mirror-image arm ends) + 7 one-sided flat tetrominoes.
    assert [len(enumerate_structures(n)) for n in range(5)] == [1, 1, 2, 4, 15]
    assert all(is_buildable(frozenset(s)) for s in enumerate_structures(4))
    names = library(4)
    assert len(names) == 15 and not any(name.startswith("n4-") for name in names)
    assert names["T"] == canonical(T) and names["L"] == canonical(L)


def test_mirror_images_swap_left_and_right_labels():
    swap = {"left": "right", "right": "left"}

    def mirrored(cells):
        return canonical({(-x, y, z) for x, y, z in cells})

    chiral = 0
    for size in range(4):
        for state in enumerate_structures(size):
            mirror = {a.successor: a.label for a in actions(mirrored(state))}
            for action in actions(state):
                expected = "-".join(swap.get(p, p) for p in action.label.split("-"))
                assert mirror[mirrored(action.successor)] == expected
                chiral += expected != action.label
    assert chiral > 0  # some placements are mirror images of each other
    labels = [a.label for a in actions(parse_state("0,0,0;0,0,1;1,0,0"))]
    assert "side@corner-h1-left" in labels and "side@corner-h1-right" in labels
