"""The quotient action space A(s): distinct canonical successors, with stable readable labels.

Two placements are the same action iff they give the same canonical successor. A label is the
coarsest description that tells the state's actions apart: the kind (`place` for the first
block, `up` on top of a block, `side` on the table), then where (`side@inline`, `side@corner`,
`up@end`, ...), then a height (`up@end-z2`, `side@inline-h1`: the neighbour column's height), then a
hand (`left`/`right`: the turn from the neighbour's neighbour, which tells mirror images apart;
the group has no flips), and last a rank `#k` among actions that are still alike.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache

from ppbr.blocks.errors import PlacementError
from ppbr.blocks.group import Canonical, canonical
from ppbr.blocks.lattice import HORIZONTAL, Cell, Structure, as_structure, placements

NONE_LABEL = "none"  # the robot's only action when the human placed the last block


@dataclass(frozen=True)
class Action:
    """A quotient action: its label at the state and the canonical successor it produces."""

    label: str
    successor: Canonical


def successors(structure: Iterable[Iterable[int]]) -> dict[Canonical, tuple[Cell, ...]]:
    """Canonical successor -> the placement cells (structure's own coordinates) that give it."""
    return dict(_successors(as_structure(structure)))


@lru_cache(maxsize=1 << 16)
def _successors(structure: Structure) -> tuple[tuple[Canonical, tuple[Cell, ...]], ...]:
    found: dict[Canonical, list[Cell]] = {}
    for cell in placements(structure):
        found.setdefault(canonical(structure | {cell}), []).append(cell)
    return tuple(sorted((succ, tuple(cells)) for succ, cells in found.items()))


def realizing_cells(
    structure: Iterable[Iterable[int]], successor_canonical: Iterable[Iterable[int]]
) -> list[Cell]:
    """Every cell c (structure's coordinates) with canonical(structure | {c}) == successor.

    For the empty structure every z = 0 cell qualifies; its representative (0, 0, 0) is
    returned. An empty list means the successor is not one placement away.
    """
    target = canonical(successor_canonical)
    return list(successors(structure).get(target, ()))


def actions(state: Iterable[Iterable[int]]) -> tuple[Action, ...]:
    """A(s) for a state (any coordinates), sorted by label."""
    return _actions(canonical(state))


@lru_cache(maxsize=1 << 16)
def _actions(state: Canonical) -> tuple[Action, ...]:
    structure = frozenset(state)
    options = _successors(structure)
    descriptors = [_action_descriptor(structure, cells) for _, cells in options]
    labels = _unique_labels(descriptors)
    return tuple(
        sorted(
            (Action(label, succ) for label, (succ, _) in zip(labels, options, strict=True)),
            key=lambda a: a.label,
        )
    )


def action_by_label(state: Iterable[Iterable[int]], label: str) -> Action:
    """The action of a state with this label (PlacementError naming the choices otherwise)."""
    options = actions(state)
    for action in options:
        if action.label == label:
            return action
    raise PlacementError(
        f"no action {label!r} at state {canonical(state)}; actions: {[a.label for a in options]}"
    )


def action_for_successor(
    state: Iterable[Iterable[int]], successor: Iterable[Iterable[int]]
) -> Action | None:
    """The action of a state that produces this successor, or None if none does."""
    target = canonical(successor)
    for action in actions(state):
        if action.successor == target:
            return action
    return None


def _action_descriptor(structure: Structure, cells: tuple[Cell, ...]) -> tuple[str, ...]:
    """The smallest placement description; its hand only if all such placements agree
    (an action realised both ways, e.g. an achiral successor, has no hand)."""
    described = sorted(_describe(structure, c) for c in cells)
    first = described[0]
    hands = {d[3] for d in described if d[:3] == first[:3]}
    return first if len(hands) == 1 else (*first[:3], "")


def _unique_labels(descriptors: list[tuple[str, ...]]) -> list[str]:
    """Per action, the shortest descriptor prefix no other action shares, then a rank."""
    labels: list[str] = []
    for d in descriptors:
        for depth in range(1, len(d) + 1):
            if sum(1 for e in descriptors if e[:depth] == d[:depth]) == 1:
                labels.append(_render(d[:depth]))
                break
        else:
            twins = sorted(i for i, e in enumerate(descriptors) if e == d)
            labels.append(f"{_render(d)}#{twins.index(len(labels)) + 1}")
    if len(set(labels)) != len(labels):  # the vocabularies of the parts are disjoint
        raise AssertionError(f"action labels collide: {labels}")
    return labels


def _render(parts: tuple[str, ...]) -> str:
    kind, *rest = parts
    qualifiers = [p for p in rest if p]
    return kind + ("@" + "-".join(qualifiers) if qualifiers else "")


def _describe(structure: Structure, cell: Cell) -> tuple[str, str, str, str]:
    """(kind, where, height, hand) of one placement, e.g. ("side", "corner", "h1", "left")."""
    if not structure:
        return ("place", "", "", "")
    x, y, z = cell
    footprint = {(cx, cy) for cx, cy, _ in structure}
    if z > 0:
        near = [(x + dx, y + dy) for dx, dy in HORIZONTAL if (x + dx, y + dy) in footprint]
        hand = _hand(footprint, (x, y), near[0]) if len(near) == 1 else ""
        return ("up", _footprint_role(footprint, (x, y)), f"z{z}", hand)
    touching = [(x + dx, y + dy) for dx, dy in HORIZONTAL if (x + dx, y + dy) in footprint]
    if len(touching) >= 2:
        return ("side", f"fill{len(touching)}", "", "")
    nx, ny = touching[0]
    height = sum(1 for c in structure if c[:2] == (nx, ny))
    others = [(nx + dx, ny + dy) for dx, dy in HORIZONTAL if (nx + dx, ny + dy) in footprint]
    if not others:
        where = ""
    elif (2 * nx - x, 2 * ny - y) in footprint:
        where = "inline"
    else:
        where = "corner"
    return ("side", where, f"h{height}", _hand(footprint, (x, y), (nx, ny)))


def _hand(footprint: set[tuple[int, int]], p: tuple[int, int], m: tuple[int, int]) -> str:
    """`left`/`right`: the sign of the first turn met walking from p through m and straight on.

    A yaw rotation keeps the sign and a mirror flips it, so it separates mirror images.
    """
    ux, uy = m[0] - p[0], m[1] - p[1]
    prev, here = p, m
    for _ in range(len(footprint)):
        signs = set()
        for dx, dy in HORIZONTAL:
            k = (here[0] + dx, here[1] + dy)
            cross = ux * dy - uy * dx
            if k != prev and k in footprint and cross != 0:
                signs.add(1 if cross > 0 else -1)
        if signs:
            return {1: "left", -1: "right"}.get(sum(signs), "")
        ahead = (here[0] + ux, here[1] + uy)
        if ahead not in footprint:
            return ""
        prev, here = here, ahead
    return ""


_ROLES = {0: "", 1: "end", 3: "tee", 4: "cross"}


def _footprint_role(footprint: set[tuple[int, int]], xy: tuple[int, int]) -> str:
    """The column's place in the table footprint: end, middle, corner, tee, cross (or alone)."""
    x, y = xy
    near = [(dx, dy) for dx, dy in HORIZONTAL if (x + dx, y + dy) in footprint]
    if len(near) == 2:
        (ax, ay), (bx, by) = near
        return "middle" if (ax + bx, ay + by) == (0, 0) else "corner"
    return _ROLES[len(near)]
