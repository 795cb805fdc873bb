"""Which cells an end effector can place, from the lattice alone (no simulation): the cheap
query an episode asks before any motion, so that a quotient action with several realizing
cells can pick one its gripper can place."""

from __future__ import annotations

from collections.abc import Iterable

from ppbr.blocks import Cell
from sim.scene import GRIPPERS, Gripper

# The wrist's flange sits 0.135 m above the held cube's centre (assets/jaws.xml,
# assets/suction.xml): 0.11 m above its top face, just over two cube edges. A neighbour
# column reaching more than this many cells above the placed cube's top meets the wrist
# (link7's 4 cm radius covers the neighbouring cells' centres' half).
WRIST_CLEAR_CELLS: int = 2


def placeable(gripper: Gripper, structure_cells: Iterable[Cell], cell: Cell) -> str | None:
    """None when `gripper` can set a cube down at `cell` of a structure (cells in the
    structure's own lattice coordinates), else the reason it cannot.

    Both grippers need the cell free and supported, nothing above it, and no neighbour
    column that rises into the wrist. The jaws also need one horizontal axis with no
    neighbour on either side in the cell's layer (their fingers close across it); the
    vacuum cup holds the cube by its top and places corner cells too.
    """
    if gripper not in GRIPPERS:
        raise ValueError(f"unknown gripper {gripper!r}; choose one of {GRIPPERS}")
    cells = set(structure_cells)
    x, y, z = cell
    if cell in cells:
        return f"cell {cell} is occupied"
    if z < 0:
        return f"cell {cell} is below the table"
    if z > 0 and (x, y, z - 1) not in cells:
        return f"cell {cell} is not supported: nothing below it"
    if any(c[0] == x and c[1] == y and c[2] > z for c in cells):
        return f"cell {cell} has a block above it: its top is not free"
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        tops = [c[2] for c in cells if (c[0], c[1]) == (x + dx, y + dy)]
        if tops and max(tops) > z + WRIST_CLEAR_CELLS:
            return (f"the column at ({x + dx}, {y + dy}) rises {max(tops) - z} cells above "
                    f"{cell}: it meets the wrist")
    if gripper == "jaws":
        along_x = (x + 1, y, z) in cells or (x - 1, y, z) in cells
        along_y = (x, y + 1, z) in cells or (x, y - 1, z) in cells
        if along_x and along_y:
            return f"cell {cell} has neighbours across both axes: no room for the jaws"
    return None
