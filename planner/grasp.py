"""Which way the jaws may close on a cube: never towards a block next to it."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sim.angles import QUARTER, wrap

OTHER_LAYER = 0.95  # a block this many edges higher or lower sits in another layer (5 % slack)
FACE_NEIGHBOUR = 1.2  # centres closer than this (edges) are face neighbours, not diagonal

# Geometry of the jaws (assets/arm.xml): a finger reaches 0.052 m from the tool axis when
# open (0.04 travel + 0.012 finger) and is 0.02 m wide across the squeeze direction.
FINGER_REACH: float = 0.052
FINGER_HALF_WIDTH: float = 0.01
MARGIN: float = 0.004


def natural_squeeze(position: np.ndarray) -> float:
    """Squeeze angle of the ready pose turned towards `position` (the wrist at mid-range)."""
    return math.atan2(position[1], position[0]) - math.pi / 2


def free_squeeze_angles(
    center: np.ndarray, yaw: float, others: Sequence[np.ndarray], edge: float
) -> list[float]:
    """The cube's four face-normal directions (yaw + k * 90 deg) along which open jaws touch
    no other block at the cube's height."""
    free = []
    for k in range(4):
        angle = yaw + k * QUARTER
        along = np.array([math.cos(angle), math.sin(angle)])
        across = np.array([-along[1], along[0]])
        blocked = False
        for other in others:
            d = np.asarray(other) - center
            if abs(d[2]) >= edge * OTHER_LAYER:
                continue  # above or below: the jaws sit beside the cube, not under it
            reach = abs(float(d[:2] @ along)) - edge / 2
            width = abs(float(d[:2] @ across)) - edge / 2
            if reach < FINGER_REACH + MARGIN and width < FINGER_HALF_WIDTH + MARGIN:
                blocked = True
                break
        if not blocked:
            free.append(angle)
    # The jaws close from both sides: an axis is free only if both its directions are.
    return [a for a in free if any(abs(wrap(a + math.pi - b)) < 1e-6 for b in free)]


def closest(angles: Sequence[float], preferred: float) -> float:
    """The angle nearest `preferred` (mod 2 pi)."""
    return min(angles, key=lambda a: abs(wrap(a - preferred)))


def away_from_neighbours(
    center: np.ndarray, others: Sequence[np.ndarray], edge: float
) -> np.ndarray:
    """Unit horizontal vector pointing away from the face neighbours in the cube's layer, or
    zero when there are none (or they surround it symmetrically)."""
    push = np.zeros(3)
    for other in others:
        d = np.asarray(center) - np.asarray(other)
        if abs(d[2]) < edge / 2 and np.linalg.norm(d[:2]) < FACE_NEIGHBOUR * edge:
            push[:2] += d[:2] / np.linalg.norm(d[:2])
    norm = np.linalg.norm(push)
    return push / norm if norm > 1e-6 else push
