"""A picture of a symbolic structure with numpy alone: three orthographic views of the cells
(from above, shaded by height; from the front, x–z; from the side, y–z), side by side."""

from __future__ import annotations

import numpy as np

from ppbr.blocks import Canonical

CELL_PX = 24  # one cube's side in the picture: small goals stay legible at 4 to 6 blocks
GAP_PX = 8  # between the views and at the border
BACKGROUND = np.array([245, 245, 240], dtype=np.uint8)
GRID = np.array([215, 215, 210], dtype=np.uint8)
BLOCK_LOW = np.array([70, 110, 190], dtype=np.float64)  # a cube on the table
BLOCK_HIGH = np.array([230, 140, 50], dtype=np.float64)  # the highest possible cube
EDGE = np.array([30, 30, 30], dtype=np.uint8)


def image_shape(size: int) -> tuple[int, int, int]:
    """The picture's (height, width, 3) for structures of up to `size` blocks: fixed per size."""
    side = size * CELL_PX
    return side + 2 * GAP_PX, 3 * side + 4 * GAP_PX, 3


def draw_cells(state: Canonical, size: int) -> np.ndarray:
    """An RGB uint8 picture of the canonical cells in the size³ box."""
    height, width, _ = image_shape(size)
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = BACKGROUND
    side = size * CELL_PX
    for panel in range(3):
        x0 = GAP_PX + panel * (side + GAP_PX)
        img[GAP_PX : GAP_PX + side, x0 : x0 + side] = GRID
        img[GAP_PX + 1 : GAP_PX + side - 1, x0 + 1 : x0 + side - 1] = BACKGROUND
    top: dict[tuple[int, int], int] = {}
    for x, y, z in state:
        top[(x, y)] = max(top.get((x, y), -1), z)
    for (x, y), z in top.items():  # from above: y grows downwards, the colour gives height
        _square(img, 0, size, x, y, _colour(z, size))
    for x, _, z in sorted(state, key=lambda c: -c[1]):  # from the front: z up
        _square(img, 1, size, x, size - 1 - z, _colour(z, size))
    for _, y, z in sorted(state, key=lambda c: -c[0]):  # from the side: z up
        _square(img, 2, size, y, size - 1 - z, _colour(z, size))
    return img


def _colour(z: int, size: int) -> np.ndarray:
    t = z / max(1, size - 1)
    return ((1 - t) * BLOCK_LOW + t * BLOCK_HIGH).astype(np.uint8)


def _square(img: np.ndarray, panel: int, size: int, col: int, row: int,
            colour: np.ndarray) -> None:
    side = size * CELL_PX
    x0 = GAP_PX + panel * (side + GAP_PX) + col * CELL_PX
    y0 = GAP_PX + row * CELL_PX
    img[y0 : y0 + CELL_PX, x0 : x0 + CELL_PX] = EDGE
    img[y0 + 1 : y0 + CELL_PX - 1, x0 + 1 : x0 + CELL_PX - 1] = colour
