"""An independent oracle for the quotient action labels of `ppbr.blocks.actions`.

Every expected label below was derived by hand from the module docstring and SPEC §2, not by
running the code. The rules, as used in the derivations (x to the right, y up, turns seen from
above):

- kind: `place` (empty state), `up` (z > 0, on top of a column), `side` (z = 0).
- side, touching >= 2 columns: where = `fill<n>`, no height, no hand. Touching one column m:
  height `h<k>` = blocks in m's column; where = "" if m has no other table neighbour, `inline`
  if the cell beyond m (2m - p) is in the footprint, else `corner`.
- up: where = the column's role in the footprint by its number of table neighbours (0 "", 1
  `end`, 2 `middle` if opposite else `corner`, 3 `tee`, 4 `cross`); height `z<z>`; a hand only
  when the column has exactly one neighbour m.
- hand of (p, m): walk from p through m straight on; at the first cell with a footprint
  neighbour off the line (not the cell we came from), `left` if all such lie to the left of
  the walking direction, `right` if all to the right, "" if both; "" if the walk leaves the
  footprint first.
- an action's descriptor is the smallest of its placements' descriptors; its hand is dropped
  if its placements with that (kind, where, height) disagree on the hand.
- label: the shortest descriptor prefix no other action shares, written kind@a-b-c with empty
  parts skipped; if even the whole descriptor is shared, `#k` = rank of the action among its
  twins in the order of their canonical successors (sorted cell tuples).

Each state maps label -> one cell whose placement realises it, so each expected successor is
an explicit cell set: the state plus that cell. `canonical` is used only to compare sets.
"""

from __future__ import annotations

import pytest

from ppbr.blocks import actions, canonical, realizing_cells
from ppbr.blocks.actions import (
    _action_descriptor,
    _describe,
    _footprint_role,
    _hand,
    _render,
    _unique_labels,
)

Cell = tuple[int, int, int]
XY = tuple[int, int]


def _flat(*xy: XY) -> frozenset[Cell]:
    """A one-layer structure from table coordinates."""
    return frozenset((x, y, 0) for x, y in xy)


EMPTY: frozenset[Cell] = frozenset()
ONE = _flat((0, 0))
COLUMN2 = frozenset({(0, 0, 0), (0, 0, 1)})
DOMINO = _flat((0, 0), (1, 0))
I3 = _flat((0, 0), (1, 0), (2, 0))
V_FLAT = _flat((0, 0), (1, 0), (0, 1))  # the L-tromino, corner at the origin
V_UPRIGHT = frozenset({(0, 0, 0), (0, 0, 1), (1, 0, 0)})  # a stacked column with a foot
T_FLAT = _flat((0, 0), (1, 0), (2, 0), (1, 1))
L_FLAT = _flat((0, 0), (1, 0), (2, 0), (2, 1))
S_FLAT = _flat((0, 0), (1, 0), (1, 1), (2, 1))
O_FLAT = _flat((0, 0), (1, 0), (0, 1), (1, 1))
VU_TURNED = frozenset({(3, 5, 0), (3, 5, 1), (3, 6, 0)})  # V-upright, (x, y) -> (-y, x), +(3, 5)

# label -> a realising cell, per state (derivations in the comments).
EXPECTED: dict[str, tuple[frozenset[Cell], dict[str, Cell]]] = {
    # the first block: one action
    "empty": (EMPTY, {"place": (0, 0, 0)}),
    # one block: the four sides are one action (no other column: where ""), and on top
    "one": (ONE, {"side": (1, 0, 0), "up": (0, 0, 1)}),
    # a column of two: the same two kinds; the kind alone tells them apart
    "column2": (COLUMN2, {"side": (1, 0, 0), "up": (0, 0, 2)}),
    # domino: (2,0) beyond (1,0) continues the line (inline); (0,1) etc. bend it (corner:
    # hands left at (0,1), right at (0,-1), same achiral tromino -> hand dropped); both
    # tops give the same upright V
    "domino": (DOMINO, {"side@inline": (2, 0, 0), "side@corner": (0, 1, 0), "up": (0, 0, 1)}),
    # I3: (3,0) inline; end corners (2,1): walking -y the first off-line cell (1,0) is on the
    # right -> right (L-flat), (0,1): (1,0) on the left -> left (J-flat); the middle corner
    # (1,1): (0,0) and (2,0) on both sides -> "" (T-flat); tops: end vs middle column
    "I3": (
        I3,
        {
            "side@inline": (3, 0, 0),
            "side@corner-h1-right": (2, 1, 0),
            "side@corner-h1-left": (0, 1, 0),
            "side@corner-h1": (1, 1, 0),
            "up@end": (0, 0, 1),
            "up@middle": (1, 0, 1),
        },
    ),
    # V-flat (corner at the origin): (-1,0) inline, first turn to (0,1) on the left; (0,-1)
    # inline, turn to (1,0) on the right: the same T-flat both ways -> no hand. (2,0) walks
    # -x through (1,0) to (0,0), whose (0,1) is on the right (J-flat); (0,2) walks -y to
    # (0,0), whose (1,0) is on the left (L-flat). Corners: (1,-1) next to (1,0), (0,0) on
    # the left (S-flat); (-1,1) next to (0,1), (0,0) on the right (Z-flat). (1,1) touches
    # two columns (O-flat). Tops: the corner column has two neighbours (no hand); the arm
    # ends: (1,0) looking at (0,0) sees (0,1) on the right, (0,1) sees (1,0) on the left.
    "V-flat": (
        V_FLAT,
        {
            "side@inline-h1": (-1, 0, 0),
            "side@inline-h1-right": (2, 0, 0),
            "side@inline-h1-left": (0, 2, 0),
            "side@corner-h1-left": (1, -1, 0),
            "side@corner-h1-right": (-1, 1, 0),
            "side@fill2": (1, 1, 0),
            "up@corner": (0, 0, 1),
            "up@end-z1-right": (1, 0, 1),
            "up@end-z1-left": (0, 1, 1),
        },
    ),
    # V-upright (column of two at the origin, foot at (1,0)): next to the tall column the
    # height is h2, next to the foot h1. (-1,0) inline h2 (T); (2,0) inline h1 (L-low);
    # (0,+-1) corner h2, hands left/right, the same achiral V-corner -> no hand; (1,1)
    # corner h1, (0,0) on the right (V-arm-b), (1,-1) on the left (V-arm-a). Tops: z2 on
    # the column (L), z1 on the foot (O-standing); both ends, straight walks -> no hand.
    "V-upright": (
        V_UPRIGHT,
        {
            "side@inline-h2": (-1, 0, 0),
            "side@inline-h1": (2, 0, 0),
            "side@corner-h2": (0, 1, 0),
            "side@corner-h1-right": (1, 1, 0),
            "side@corner-h1-left": (1, -1, 0),
            "up@end-z2": (0, 0, 2),
            "up@end-z1": (1, 0, 1),
        },
    ),
    # T-flat (bar (0..2,0), stem (1,1)): (-1,0) walks +x to (1,0), whose (1,1) is on the
    # left; (3,0) walks -x, (1,1) on the right (the two chiral Y pentominoes). (0,-1): (1,0)
    # on the right; (2,-1): on the left (the two F pentominoes). (1,-1) inline under the
    # middle: (0,0) and (2,0) on both sides -> "" (X); (1,2) inline on the stem, walks to
    # (1,0): both sides -> "" (T pentomino): twins, ranked by canonical successor:
    # T5 = (0,0),(0,1),(0,2),(1,1),(2,1) < X = (0,1),(1,0),... -> T5 #1, X #2.
    # (0,1) and (2,1) touch two columns each (the two P pentominoes): twins again;
    # canonical P via (2,1) = (0,0),(0,1),(0,2),(1,0),(1,1) < P via (0,1) =
    # (0,0),(0,1),(0,2),(1,1),(1,2) -> (2,1) #1, (0,1) #2.
    # Tops: (1,0) has three neighbours (tee); (0,0) sees (1,1) on the left at (1,0); (2,0)
    # on the right; the stem (1,1) looks at (1,0) and sees both sides -> "".
    "T-flat": (
        T_FLAT,
        {
            "side@inline-h1-left": (-1, 0, 0),
            "side@inline-h1-right": (3, 0, 0),
            "side@corner-h1-right": (0, -1, 0),
            "side@corner-h1-left": (2, -1, 0),
            "side@inline-h1#1": (1, 2, 0),
            "side@inline-h1#2": (1, -1, 0),
            "side@fill2#1": (2, 1, 0),
            "side@fill2#2": (0, 1, 0),
            "up@tee": (1, 0, 1),
            "up@end-z1-left": (0, 0, 1),
            "up@end-z1-right": (2, 0, 1),
            "up@end-z1": (1, 1, 1),
        },
    ),
    # L-flat (bar (0..2,0), foot (2,1)). Inline left: (-1,0) (walk +x, turn to (2,1) at
    # (2,0): left; L pentomino) and (2,-1) (walk +y, at (2,0) the cell (1,0) is on the
    # left; T pentomino): L5 = (0,0),(0,1),(0,2),(0,3),(1,0) < T5 = (0,0),(0,1),(0,2),(1,1)
    # -> #1, #2. Inline right: (3,0) (walk -x, (2,1) on the right; Y) and (2,2) (walk -y to
    # (2,0), (1,0) on the right; V pentomino): Y = (0,0),(0,1),(0,2),(0,3),(1,1) <
    # V5 = (0,0),(0,1),(0,2),(1,0),(2,0). Corner left: (0,1) ((1,0) on the left; U) and
    # (3,1) (walk -x at (2,1), (2,0) on the left; N): U = (0,0),(0,1),(0,2),(1,0),(1,2) <
    # N = (0,0),(1,0),(1,1),(2,1),(3,1). Corner right: (0,-1) only. (1,-1) corner under the
    # middle: both sides -> "". (1,1) touches (1,0) and (2,1). Tops: (0,0) end, left (walk
    # +x to (2,0), turn to (2,1)); (1,0) middle; (2,0) corner; (2,1) end, looking at (2,0)
    # it sees (1,0) on the right.
    "L-flat": (
        L_FLAT,
        {
            "side@inline-h1-left#1": (-1, 0, 0),
            "side@inline-h1-left#2": (2, -1, 0),
            "side@inline-h1-right#1": (3, 0, 0),
            "side@inline-h1-right#2": (2, 2, 0),
            "side@corner-h1-left#1": (0, 1, 0),
            "side@corner-h1-left#2": (3, 1, 0),
            "side@corner-h1-right": (0, -1, 0),
            "side@corner-h1": (1, -1, 0),
            "side@fill2": (1, 1, 0),
            "up@end-z1-left": (0, 0, 1),
            "up@middle": (1, 0, 1),
            "up@corner": (2, 0, 1),
            "up@end-z1-right": (2, 1, 1),
        },
    ),
    # S-flat ((0,0),(1,0) / (1,1),(2,1)), symmetric under a half turn, so (-1,0) ~ (3,1),
    # (0,-1) ~ (2,2), (1,-1) ~ (1,2), (0,1) ~ (2,0). (-1,0) inline, at (1,0) the cell (1,1)
    # is on the left (N); (1,-1) inline below (1,0), (0,0) on the left (F): twins,
    # F = (0,0),(1,0),(1,1),(1,2),(2,1) < N = (0,0),(1,0),(1,1),(2,1),(3,1). (0,-1) corner,
    # the only corner (W). (0,1) touches (0,0) and (1,1) (P). Tops: ends (0,0)/(2,1) and
    # corners (1,0)/(1,1).
    "S-flat": (
        S_FLAT,
        {
            "side@corner": (0, -1, 0),
            "side@fill2": (0, 1, 0),
            "side@inline-h1-left#1": (1, -1, 0),
            "side@inline-h1-left#2": (-1, 0, 0),
            "up@corner": (1, 0, 1),
            "up@end": (0, 0, 1),
        },
    ),
    # O-flat: every side cell is inline; (2,0) walks -x to (1,0), (1,1) on the right;
    # (2,1) walks -x to (1,1), (1,0) on the left (the two P pentominoes); one top.
    "O-flat": (
        O_FLAT,
        {"side@inline-h1-right": (2, 0, 0), "side@inline-h1-left": (2, 1, 0), "up": (0, 0, 1)},
    ),
}


@pytest.mark.parametrize("name", list(EXPECTED))
def test_labels_and_successors_match_the_hand_derivation(name: str) -> None:
    state, expected = EXPECTED[name]
    found = {a.label: a.successor for a in actions(state)}
    assert sorted(found) == sorted(expected)
    for label, cell in expected.items():
        assert found[label] == canonical(state | {cell}), label


def test_a_few_successors_written_out() -> None:
    """Successors as whole cell sets, in the state's own coordinates."""
    by_label = {a.label: a.successor for a in actions(I3)}
    # J-flat: the corner block next to the bar's start, on the left of the walk
    j_flat = {(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0)}
    assert by_label["side@corner-h1-left"] == canonical(j_flat)
    # T: a block on the middle of the bar
    assert by_label["up@middle"] == canonical({(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)})
    by_label = {a.label: a.successor for a in actions(V_UPRIGHT)}
    # L: the column grows to three
    assert by_label["up@end-z2"] == canonical({(0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 0)})
    by_label = {a.label: a.successor for a in actions(T_FLAT)}
    # the T pentomino (stem of two) is rank 1 of the two handless inline twins
    t5 = {(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 1, 0), (1, 2, 0)}
    assert by_label["side@inline-h1#1"] == canonical(t5)
    # and the plus is rank 2
    x5 = {(1, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0), (1, 2, 0)}
    assert by_label["side@inline-h1#2"] == canonical(x5)


def test_realizing_cells_of_the_square_sides() -> None:
    """O-flat: each P pentomino comes from four cells, one per side (a quarter turn about the
    square's centre (1/2, 1/2) maps (x, y) to (1 - y, x))."""
    by_label = {a.label: a.successor for a in actions(O_FLAT)}
    right = sorted(realizing_cells(O_FLAT, by_label["side@inline-h1-right"]))
    left = sorted(realizing_cells(O_FLAT, by_label["side@inline-h1-left"]))
    assert right == [(-1, 1, 0), (0, -1, 0), (1, 2, 0), (2, 0, 0)]
    assert left == [(-1, 0, 0), (0, 2, 0), (1, -1, 0), (2, 1, 0)]


def test_ranked_tops_of_a_square_with_one_raised_corner() -> None:
    """Square with (0,0) raised: every column is a corner. (0,0,2) is z2; (1,0,1) and (0,1,1)
    raise an adjacent pair (one achiral successor); (1,1,1) the diagonal pair. The two z1
    actions share their whole descriptor: ranked by canonical successor, adjacent
    (0,0,0),(0,0,1),(0,1,0),(0,1,1),... before diagonal (0,0,0),(0,0,1),(0,1,0),(1,0,0),..."""
    state = O_FLAT | {(0, 0, 1)}
    tops = {a.label: a.successor for a in actions(state) if a.label.startswith("up")}
    assert tops == {
        "up@corner-z2": canonical(state | {(0, 0, 2)}),
        "up@corner-z1#1": canonical(state | {(1, 0, 1)}),
        "up@corner-z1#2": canonical(state | {(1, 1, 1)}),
    }


def _turn(xy: XY, turns: int, shift: XY) -> XY:
    """A quarter turn (x, y) -> (-y, x), `turns` times, then a translation."""
    x, y = xy
    for _ in range(turns):
        x, y = -y, x
    return (x + shift[0], y + shift[1])


HAND_CASES = [
    # (footprint, p, m, hand): p is where the walk starts, m the first cell
    ({(0, 0), (1, 0), (2, 0)}, (3, 0), (2, 0), ""),  # straight off the end: no turn
    ({(0, 0), (1, 0), (2, 0)}, (2, 1), (2, 0), "right"),  # walking -y, (1,0) to the right
    ({(0, 0), (1, 0), (2, 0)}, (0, 1), (0, 0), "left"),  # walking -y, (1,0) to the left
    ({(0, 0), (1, 0), (2, 0)}, (1, 1), (1, 0), ""),  # both sides
    ({(0, 0), (1, 0), (2, 0), (2, 1)}, (-1, 0), (0, 0), "left"),  # turn met after 3 cells
    ({(0, 0), (1, 0), (2, 0), (2, -1)}, (-1, 0), (0, 0), "right"),  # its mirror image
    ({(0, 0), (1, 0), (0, 1)}, (1, 0), (0, 0), "right"),  # p inside the footprint (a top)
    ({(0, 0), (1, 0), (0, 1)}, (0, 1), (0, 0), "left"),
    ({(0, 0), (1, 0), (2, 0), (1, 1)}, (1, 1), (1, 0), ""),  # a stem looking at a bar
    ({(0, 0), (1, 0)}, (0, 0), (1, 0), ""),  # a domino: nothing off the line
]


@pytest.mark.parametrize("turns", range(4))
@pytest.mark.parametrize(("footprint", "p", "m", "hand"), HAND_CASES)
def test_hand_on_drawn_footprints(footprint: set[XY], p: XY, m: XY, hand: str, turns: int) -> None:
    """A yaw rotation and a translation keep the hand (the docstring's invariance); the
    translation keeps x and y apart."""
    shift = (7, -3)
    moved = {_turn(c, turns, shift) for c in footprint}
    assert _hand(moved, _turn(p, turns, shift), _turn(m, turns, shift)) == hand


@pytest.mark.parametrize(("footprint", "p", "m", "hand"), HAND_CASES)
def test_hand_of_a_mirror_image_is_swapped(footprint: set[XY], p: XY, m: XY, hand: str) -> None:
    swap = {"left": "right", "right": "left", "": ""}

    def mirror(c: XY) -> XY:
        return (-c[0] + 4, c[1] + 2)

    assert _hand({mirror(c) for c in footprint}, mirror(p), mirror(m)) == swap[hand]


def test_hand_of_a_walk_that_meets_no_turn_is_empty() -> None:
    """No turn met, however the walk ends: off the footprint, or out of steps (m outside the
    footprint, which no caller passes: the walk is then cut after len(footprint) steps)."""
    assert _hand({(2, 0), (3, 0)}, (0, 0), (1, 0)) == ""
    assert _hand({(2, 0)}, (0, 0), (1, 0)) == ""


ROLE_CASES = [
    ({(3, 3)}, (3, 3), ""),  # alone
    ({(0, 0), (1, 0)}, (0, 0), "end"),
    ({(0, 0), (1, 0), (2, 0)}, (1, 0), "middle"),  # along x
    ({(5, 5), (5, 6), (5, 7)}, (5, 6), "middle"),  # along y
    ({(0, 0), (1, 0), (0, 1)}, (0, 0), "corner"),  # neighbours +x, +y
    ({(0, 0), (-1, 0), (0, 1)}, (0, 0), "corner"),  # +y, -x
    ({(0, 0), (-1, 0), (0, -1)}, (0, 0), "corner"),  # -x, -y
    ({(0, 0), (1, 0), (0, -1)}, (0, 0), "corner"),  # +x, -y
    ({(0, 0), (1, 0), (2, 0), (1, 1)}, (1, 0), "tee"),
    ({(1, 0), (0, 1), (1, 1), (2, 1), (1, 2)}, (1, 1), "cross"),
    ({(1, 0), (0, 1), (1, 1), (2, 1), (1, 2)}, (1, 2), "end"),
]


@pytest.mark.parametrize(("footprint", "xy", "role"), ROLE_CASES)
def test_footprint_role_on_drawn_footprints(footprint: set[XY], xy: XY, role: str) -> None:
    assert _footprint_role(footprint, xy) == role


@pytest.mark.parametrize(
    ("structure", "cell", "descriptor"),
    [
        (EMPTY, (0, 0, 0), ("place", "", "", "")),
        (ONE, (1, 0, 0), ("side", "", "h1", "")),  # no other column: where and hand empty
        (ONE, (0, 0, 1), ("up", "", "z1", "")),
        (frozenset({(4, 2, 0), (4, 2, 1)}), (4, 3, 0), ("side", "", "h2", "")),
        (frozenset({(4, 2, 0), (4, 2, 1)}), (4, 2, 2), ("up", "", "z2", "")),
        (V_FLAT, (1, 1, 0), ("side", "fill2", "", "")),
        (_flat((0, 0), (0, 1), (1, 0), (2, 0), (2, 1)), (1, 1, 0), ("side", "fill3", "", "")),
        (V_UPRIGHT, (-1, 0, 0), ("side", "inline", "h2", "")),
        (V_UPRIGHT, (1, 1, 0), ("side", "corner", "h1", "right")),
        (V_UPRIGHT, (0, 1, 0), ("side", "corner", "h2", "left")),
        (V_UPRIGHT, (0, 0, 2), ("up", "end", "z2", "")),
        # V-upright turned a quarter ((x, y) -> (-y, x)) and moved by (3, 5)
        (VU_TURNED, (3, 4, 0), ("side", "inline", "h2", "")),
        (VU_TURNED, (2, 6, 0), ("side", "corner", "h1", "right")),
        (VU_TURNED, (2, 5, 0), ("side", "corner", "h2", "left")),
        (VU_TURNED, (3, 6, 1), ("up", "end", "z1", "")),
        (V_FLAT, (1, 0, 1), ("up", "end", "z1", "right")),
        (V_FLAT, (0, 0, 1), ("up", "corner", "z1", "")),
        # V-flat turned a quarter and moved by (2, 3): (0,0),(0,1),(-1,0) -> +(2,3)
        (_flat((2, 3), (2, 4), (1, 3)), (2, 4, 1), ("up", "end", "z1", "right")),
        (_flat((2, 3), (2, 4), (1, 3)), (3, 3, 0), ("side", "inline", "h1", "right")),
        (T_FLAT, (1, 0, 1), ("up", "tee", "z1", "")),
    ],
)
def test_describe_one_placement(
    structure: frozenset[Cell], cell: Cell, descriptor: tuple[str, ...]
) -> None:
    assert _describe(structure, cell) == descriptor


def test_action_descriptor_drops_a_hand_only_when_placements_disagree() -> None:
    # V-flat: (-1,0) is inline-left, (0,-1) inline-right, one successor (T-flat)
    assert _action_descriptor(V_FLAT, ((-1, 0, 0), (0, -1, 0))) == ("side", "inline", "h1", "")
    assert _action_descriptor(V_FLAT, ((2, 0, 0),)) == ("side", "inline", "h1", "right")
    # L-flat of I3 from both ends: (2,1) and (0,-1) are both right
    assert _action_descriptor(I3, ((2, 1, 0), (0, -1, 0))) == ("side", "corner", "h1", "right")
    # the smallest description wins: corner < inline
    assert _action_descriptor(V_FLAT, ((2, 0, 0), (1, -1, 0))) == ("side", "corner", "h1", "left")


@pytest.mark.parametrize(
    ("parts", "text"),
    [
        (("place", "", "", ""), "place"),
        (("up",), "up"),
        (("side", "corner"), "side@corner"),
        (("side", "", "h2", ""), "side@h2"),
        (("side", "corner", "h1", "left"), "side@corner-h1-left"),
        (("up", "end", "z1", ""), "up@end-z1"),
    ],
)
def test_render(parts: tuple[str, ...], text: str) -> None:
    assert _render(parts) == text


def test_unique_labels_shortest_prefix_then_rank() -> None:
    descriptors = [("k", "a", "x"), ("k", "a", "x"), ("k", "b", "x"), ("k", "a", "x"), ("j",)]
    # "k@b" and "j" are unique at depth 2 and 1; the three equal ones are ranked in order
    assert _unique_labels(descriptors) == ["k@a-x#1", "k@a-x#2", "k@b", "k@a-x#3", "j"]
    assert _unique_labels([("k", "a", "x"), ("k", "a", "y")]) == ["k@a-x", "k@a-y"]
    assert _unique_labels([("k", "", "x")]) == ["k"]
    # every prefix of ("k", "a") is shared with ("k", "a", "x"): it is ranked
    assert _unique_labels([("k", "a"), ("k", "a", "x")]) == ["k@a#1", "k@a-x"]


def test_unique_labels_refuse_a_collision() -> None:
    # ("k","a","") and ("k","","a") are told apart at depth 3, but both render "k@a"
    colliding = [("k", "a", ""), ("k", "a", "z"), ("k", "", "a"), ("k", "", "b")]
    with pytest.raises(AssertionError, match=r"action labels collide: \['k@a', 'k@a-z', 'k@a'"):
        _unique_labels(colliding)
