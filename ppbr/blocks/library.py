"""Goal shapes: the paper's T and L by name, other named upright shapes, and every
gravity-buildable structure of n blocks, de-duplicated under the lattice group.

Unnamed enumerated structures are named `n<size>-<k>` (k = rank of the canonical form among
the unnamed ones of that size, from 1), so every structure of a size has a stable name.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache

from ppbr.blocks.actions import _actions
from ppbr.blocks.errors import GoalError, StructureError
from ppbr.blocks.group import Canonical, canonical
from ppbr.blocks.lattice import as_structure, check_buildable

# Cells as (x, y, z); each is canonicalised on use. Upright shapes stand in the x-z plane.
_SHAPES: dict[str, tuple[tuple[int, int, int], ...]] = {
    # the paper's goals (SPEC §2)
    "T": ((0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)),
    "L": ((0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 0)),
    # four-block upright shapes
    "I-standing": ((0, 0, 0), (0, 0, 1), (0, 0, 2), (0, 0, 3)),
    "O-standing": ((0, 0, 0), (1, 0, 0), (0, 0, 1), (1, 0, 1)),
    "L-low": ((0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1)),
    # a bent footprint with one raised column: at the corner, or at an arm's end (two
    # mirror images, distinct because the group has no flips)
    "V-corner": ((0, 0, 0), (0, 0, 1), (0, 1, 0), (1, 0, 0)),
    "V-arm-a": ((0, 0, 0), (0, 0, 1), (0, 1, 0), (1, 1, 0)),
    "V-arm-b": ((0, 0, 0), (0, 0, 1), (1, 0, 0), (1, 1, 0)),
    # the seven one-sided tetrominoes lying flat
    "I-lying": ((0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)),
    "O-flat": ((0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)),
    "T-flat": ((0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 1, 0)),
    "S-flat": ((0, 0, 0), (1, 0, 0), (1, 1, 0), (2, 1, 0)),
    "Z-flat": ((0, 1, 0), (1, 1, 0), (1, 0, 0), (2, 0, 0)),
    "L-flat": ((0, 0, 0), (1, 0, 0), (2, 0, 0), (2, 1, 0)),
    "J-flat": ((0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0)),
    # three-block shapes
    "I3-lying": ((0, 0, 0), (1, 0, 0), (2, 0, 0)),
    "I3-standing": ((0, 0, 0), (0, 0, 1), (0, 0, 2)),
    "V-flat": ((0, 0, 0), (1, 0, 0), (0, 1, 0)),
    "V-upright": ((0, 0, 0), (1, 0, 0), (0, 0, 1)),
}

# The paper's partial states (SPEC §2), by name for the command line.
STATES: dict[str, tuple[tuple[int, int, int], ...]] = {
    "empty": (),
    "one": ((0, 0, 0),),
    "up": ((0, 0, 0), (0, 0, 1)),
    "side": ((0, 0, 0), (1, 0, 0)),
}


def named_goals() -> dict[str, Canonical]:
    """Every named shape -> its canonical form (names are unique up to the group)."""
    return dict(_named())


@lru_cache(maxsize=1)
def _named() -> tuple[tuple[str, Canonical], ...]:
    forms = {name: canonical(check_buildable(as_structure(c), name)) for name, c in _SHAPES.items()}
    if len(set(forms.values())) != len(forms):
        raise AssertionError("two named shapes are the same under the group")
    return tuple(forms.items())


@lru_cache(maxsize=16)
def enumerate_structures(size: int) -> tuple[Canonical, ...]:
    """Every gravity-buildable structure of `size` blocks, canonical, sorted."""
    if size < 0:
        raise StructureError(f"size must be non-negative, got {size}")
    layer: set[Canonical] = {()}
    for _ in range(size):
        layer = {a.successor for state in layer for a in _actions(state)}
    return tuple(sorted(layer))


@lru_cache(maxsize=16)
def library(size: int) -> dict[str, Canonical]:
    """Name -> canonical form for every buildable structure of `size` blocks."""
    by_form = {form: name for name, form in _named() if len(form) == size}
    names: dict[str, Canonical] = {}
    unnamed = 0
    for form in enumerate_structures(size):
        if form in by_form:
            names[by_form[form]] = form
        else:
            unnamed += 1
            names[f"n{size}-{unnamed}"] = form
    return names


def goal_name(form: Iterable[Iterable[int]]) -> str:
    """The library name of a structure (its named shape, else `n<size>-<k>`)."""
    target = canonical(form)
    for name, candidate in library(len(target)).items():
        if candidate == target:
            return name
    raise GoalError(f"structure {target} is not gravity-buildable")


def goal(name: str) -> Canonical:
    """The canonical form of a goal named in the library (GoalError naming the choices)."""
    named = dict(_named())
    if name in named:
        return named[name]
    if name.startswith("n") and "-" in name:
        size_text = name[1:].split("-", 1)[0]
        if size_text.isdigit() and int(size_text) <= 8:
            found = library(int(size_text)).get(name)
            if found is not None:
                return found
    raise GoalError(f"unknown goal {name!r}; named goals: {', '.join(named)}, or n<size>-<k>")


def goal_set(names: Iterable[str]) -> tuple[tuple[str, ...], tuple[Canonical, ...]]:
    """Names and forms of a goal set: distinct, all of one size, at least two."""
    return _goal_set(tuple(names))


@lru_cache(maxsize=1 << 10)
def _goal_set(listed: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[Canonical, ...]]:
    forms = tuple(goal(n) for n in listed)
    if len(set(forms)) != len(forms):
        raise GoalError(f"goal set {list(listed)} names the same shape twice")
    if len({len(f) for f in forms}) > 1:
        sizes = {n: len(f) for n, f in zip(listed, forms, strict=True)}
        raise GoalError(f"goals in a set must have one size, got {sizes}")
    if not forms:
        raise GoalError("the goal set is empty")
    return listed, forms


def parse_state(text: str) -> Canonical:
    """A state by name (`empty`, `one`, `up`, `side`) or as cells `x,y,z;x,y,z;...`."""
    text = text.strip()
    if text in STATES:
        return canonical(STATES[text])
    cells = []
    for part in text.split(";"):
        try:
            cells.append(tuple(int(v) for v in part.split(",")))
        except ValueError:
            raise StructureError(
                f"state {text!r}: {part!r} is not a cell x,y,z; names: {', '.join(STATES)}"
            ) from None
    return canonical(check_buildable(as_structure(cells), f"state {text!r}"))
