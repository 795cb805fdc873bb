"""Cells on Z³, the support rule and single-block placements (SPEC §2).

A cell is supported iff z = 0 (the table) or the cell below it is occupied. A placement adds a
cell that is supported and face-adjacent to the structure; the first block of an empty
structure may go to any z = 0 cell, which we represent by (0, 0, 0).
"""

from __future__ import annotations

from collections.abc import Iterable

from ppbr.blocks.errors import StructureError

Cell = tuple[int, int, int]
Structure = frozenset[Cell]

ORIGIN: Cell = (0, 0, 0)
HORIZONTAL: tuple[tuple[int, int], ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))
FACES: tuple[Cell, ...] = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))


def as_cell(value: Iterable[int]) -> Cell:
    """A cell as a tuple of three ints (StructureError otherwise)."""
    items = tuple(value)
    if len(items) != 3 or not all(isinstance(v, int) and not isinstance(v, bool) for v in items):
        raise StructureError(f"a cell is three integers (x, y, z), got {items!r}")
    if items[2] < 0:
        raise StructureError(f"cell {items} is below the table (z < 0)")
    return (items[0], items[1], items[2])


def as_structure(cells: Iterable[Iterable[int]]) -> Structure:
    """A frozenset of validated cells (duplicates are an error: one block per cell)."""
    listed = [as_cell(c) for c in cells]
    structure = frozenset(listed)
    if len(structure) != len(listed):
        raise StructureError(f"duplicate cells in {sorted(listed)}")
    return structure


def is_supported(cell: Cell, structure: Structure) -> bool:
    """z = 0, or the cell below is occupied."""
    x, y, z = cell
    return z == 0 or (x, y, z - 1) in structure


def neighbours(cell: Cell) -> tuple[Cell, ...]:
    """The six face neighbours of a cell (some may lie below the table)."""
    x, y, z = cell
    return tuple((x + dx, y + dy, z + dz) for dx, dy, dz in FACES)


def placements(structure: Structure) -> tuple[Cell, ...]:
    """Every cell a placement may add, sorted; (0, 0, 0) alone for the empty structure."""
    if not structure:
        return (ORIGIN,)
    free = {
        n
        for cell in structure
        for n in neighbours(cell)
        if n[2] >= 0 and n not in structure and is_supported(n, structure)
    }
    return tuple(sorted(free))


def is_connected(structure: Structure) -> bool:
    """Face-connected (the empty structure counts as connected)."""
    if not structure:
        return True
    start = min(structure)
    seen = {start}
    stack = [start]
    while stack:
        for n in neighbours(stack.pop()):
            if n in structure and n not in seen:
                seen.add(n)
                stack.append(n)
    return len(seen) == len(structure)


def is_buildable(structure: Structure) -> bool:
    """Some order of supported, adjacent placements builds it.

    Every cell supported means every column is full down to the table, so horizontal contact
    at any height implies contact on the table: buildable ⇔ connected and every cell supported.
    """
    return is_connected(structure) and all(is_supported(c, structure) for c in structure)


def check_buildable(structure: Structure, what: str = "structure") -> Structure:
    """The structure, or StructureError naming why it cannot be built."""
    unsupported = sorted(c for c in structure if not is_supported(c, structure))
    if unsupported:
        raise StructureError(f"{what} has unsupported cells {unsupported}")
    if not is_connected(structure):
        raise StructureError(f"{what} is not face-connected: {sorted(structure)}")
    return structure
