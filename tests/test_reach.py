"""planner.reach.placeable: which cells each gripper can place, from the lattice alone."""

from __future__ import annotations

import pytest

from planner.reach import placeable

L_SHAPE = {(0, 0, 0), (1, 0, 0), (0, 1, 0)}


def test_corner_cell_is_for_the_cup_only() -> None:
    corner = (1, 1, 0)  # neighbours (1, 0, 0) along y and (0, 1, 0) along x
    assert placeable("suction", L_SHAPE, corner) is None
    reason = placeable("jaws", L_SHAPE, corner)
    assert reason is not None and "both axes" in reason


def test_both_place_a_free_side_and_a_top() -> None:
    for gripper in ("jaws", "suction"):
        assert placeable(gripper, L_SHAPE, (2, 0, 0)) is None  # type: ignore[arg-type]
        assert placeable(gripper, L_SHAPE, (0, 0, 1)) is None  # type: ignore[arg-type]


@pytest.mark.parametrize("gripper", ["jaws", "suction"])
def test_impossible_cells_have_reasons(gripper: str) -> None:
    column = {(0, 0, 0), (0, 0, 1), (0, 0, 2), (0, 0, 3), (1, 0, 0)}
    cases = {
        (0, 0, 0): "occupied",
        (2, 0, 1): "not supported",
        (0, 0, -1): "below the table",
        (0, 1, 0): "wrist",  # beside a column rising 3 cells above this cell's top
    }
    for cell, words in cases.items():
        reason = placeable(gripper, column, cell)  # type: ignore[arg-type]
        assert reason is not None and words in reason, (cell, reason)
    # A block above a free cell (an overhang, not gravity-buildable) leaves no free top.
    overhang = {(1, 0, 0), (1, 0, 1), (0, 0, 1)}
    reason = placeable(gripper, overhang, (0, 0, 0))  # type: ignore[arg-type]
    assert reason is not None and "top is not free" in reason


def test_unknown_gripper_is_an_error() -> None:
    with pytest.raises(ValueError):
        placeable("magnet", L_SHAPE, (2, 0, 0))  # type: ignore[arg-type]
