"""sim.targets: robot targets corrected by where the touching neighbours really are."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.perception import BlockReading, LatticeFrame, Perception
from sim.targets import CLEARANCE, CUBE_EDGE, MAX_SHIFT_FRACTION, robot_target

FRAME = LatticeFrame.on_table(0.5, 0.0, math.radians(30.0))


def _reading(name: str, cell: tuple[int, int, int], offset_mm: tuple[float, float, float],
             yaw_deg: float = 0.0) -> BlockReading:
    pos, yaw = FRAME.cell_to_world(cell)
    c, s = math.cos(FRAME.yaw), math.sin(FRAME.yaw)
    local = np.array(offset_mm) * 1e-3
    pos = pos + np.array([c * local[0] - s * local[1], s * local[0] + c * local[1], local[2]])
    return BlockReading(name, pos, yaw + math.radians(yaw_deg), 0.0, 0.0, 0.0, yaw_deg, cell,
                        None)


def _perception(*readings: BlockReading) -> Perception:
    return Perception(frame=FRAME, cells={r.block_id: r.cell for r in readings},  # type: ignore[misc]
                      readings={r.block_id: r for r in readings})


def _local(vec: np.ndarray) -> np.ndarray:
    c, s = math.cos(FRAME.yaw), math.sin(FRAME.yaw)
    return np.array([c * vec[0] + s * vec[1], -s * vec[0] + c * vec[1], vec[2]])


def test_beside_a_block_on_its_lattice_point_the_target_moves_by_the_clearance_only() -> None:
    # The 0.2 mm smaller boxes leave 0.2 mm between lattice neighbours; the target keeps
    # CLEARANCE, so it moves away by CLEARANCE - 0.2 mm along y and not at all along x.
    target = robot_target(_perception(_reading("a", (0, 0, 0), (0, 0, 0))), (0, 1, 0))
    shift = _local(target.shift)
    assert shift[1] == pytest.approx(CLEARANCE - (FRAME.edge - CUBE_EDGE), abs=1e-9)
    assert abs(shift[0]) < 1e-12
    assert not target.squeezed and not target.clamped


def test_an_intruding_neighbour_pushes_the_target_away_with_clearance() -> None:
    # The neighbour at +x sits 3 mm into the target cell (no neighbour at -x).
    seen = _perception(_reading("b", (2, 0, 0), (-3, 0, 0)))
    target = robot_target(seen, (1, 0, 0))
    shift = _local(target.shift)
    gap = (50.0 - 3.0 - shift[0] * 1e3) - CUBE_EDGE * 1e3  # face to face, mm
    assert shift[0] < -2.5e-3
    assert gap == pytest.approx(CLEARANCE * 1e3, abs=1e-6)
    assert abs(shift[1]) < 1e-9


def test_a_neighbour_further_away_does_not_pull() -> None:
    seen = _perception(_reading("a", (0, 0, 0), (-3, 0, 0)))
    target = robot_target(seen, (1, 0, 0))
    assert np.allclose(target.shift, 0.0)


def test_a_turned_neighbour_takes_more_room() -> None:
    straight = robot_target(_perception(_reading("b", (2, 0, 0), (0, 0, 0))), (1, 0, 0))
    turned = robot_target(_perception(_reading("b", (2, 0, 0), (0, 0, 0), 5.0)), (1, 0, 0))
    assert _local(turned.shift)[0] < _local(straight.shift)[0] - 1e-3


def test_squeezed_between_neighbours_centres_the_cube() -> None:
    seen = _perception(_reading("a", (0, 0, 0), (2, 0, 0)), _reading("b", (2, 0, 0), (-2, 0, 0)))
    target = robot_target(seen, (1, 0, 0))
    assert target.squeezed
    assert abs(_local(target.shift)[0]) < 1e-9


def test_the_correction_is_bounded() -> None:
    seen = _perception(_reading("b", (2, 0, 0), (-9.8, 0, 0)))
    target = robot_target(seen, (1, 0, 0))
    assert target.clamped
    assert abs(_local(target.shift)[0]) == pytest.approx(MAX_SHIFT_FRACTION * FRAME.edge)


def test_on_top_rests_on_the_actual_block_below() -> None:
    seen = _perception(_reading("a", (0, 0, 0), (1, 1, -0.6)))
    target = robot_target(seen, (0, 0, 1))
    below = seen.readings["a"].pos
    assert target.pos[2] == pytest.approx(below[2] + CUBE_EDGE)
