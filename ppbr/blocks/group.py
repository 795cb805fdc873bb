"""The lattice SE(2) group: x/y translations and the four yaw rotations (no flips), and the
canonical form: the lexicographically smallest sorted cell tuple over the four rotations,
each translated to min x = min y = 0 (z is never translated: z = 0 is the table).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache

from ppbr.blocks.lattice import Cell, Structure, as_structure

Canonical = tuple[Cell, ...]


@dataclass(frozen=True)
class Transform:
    """σ(c) = R_z(90°·turns) c + (dx, dy, 0)."""

    turns: int
    dx: int
    dy: int

    def apply(self, cell: Cell) -> Cell:
        """The image of one cell."""
        x, y, z = rotate(cell, self.turns)
        return (x + self.dx, y + self.dy, z)

    def apply_all(self, cells: Iterable[Cell]) -> Structure:
        """The image of a set of cells."""
        return frozenset(self.apply(c) for c in cells)


def rotate(cell: Cell, turns: int) -> Cell:
    """Rotation by 90°·turns about the vertical axis: one turn maps (x, y) to (−y, x)."""
    x, y, z = cell
    for _ in range(turns % 4):
        x, y = -y, x
    return (x, y, z)


def normalise(cells: Iterable[Cell]) -> Canonical:
    """Translate so that min x = min y = 0 and sort."""
    listed = list(cells)
    if not listed:
        return ()
    mx = min(c[0] for c in listed)
    my = min(c[1] for c in listed)
    return tuple(sorted((x - mx, y - my, z) for x, y, z in listed))


def canonical(cells: Iterable[Iterable[int]]) -> Canonical:
    """The canonical form: min over the 4 rotations of the normalised sorted tuple."""
    if type(cells) is tuple:  # states are tuples: the episode loop asks for the same ones often
        try:
            return _canonical_tuple(cells)
        except TypeError:  # unhashable cells (a tuple of lists): validate without the memo
            pass
    return _canonical(as_structure(cells))


@lru_cache(maxsize=1 << 16)
def _canonical_tuple(cells: tuple[Iterable[int], ...]) -> Canonical:
    return _canonical(as_structure(cells))


@lru_cache(maxsize=1 << 16)
def _canonical(structure: Structure) -> Canonical:
    return min(normalise(rotate(c, k) for c in structure) for k in range(4))


def to_canonical(cells: Iterable[Cell]) -> Transform:
    """A σ in G with σ(cells) == canonical(cells)."""
    structure = as_structure(cells)
    target = frozenset(_canonical(structure))
    for k in range(4):
        rotated = [rotate(c, k) for c in structure]
        if not rotated:
            return Transform(0, 0, 0)
        dx = -min(c[0] for c in rotated)
        dy = -min(c[1] for c in rotated)
        sigma = Transform(k, dx, dy)
        if sigma.apply_all(structure) == target:
            return sigma
    raise AssertionError("no rotation reaches the canonical form")  # unreachable by definition
