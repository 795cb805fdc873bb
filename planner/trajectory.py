"""Tool paths: straight lines in the world, solved into joint waypoints, timed by minimum jerk."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.ik import ArmIk
from planner.poses import tool_down, wrap

PATH_STEP: float = 0.01  # metres between IK waypoints along a line
ANGLE_STEP: float = math.radians(5.0)  # radians of wrist turn between waypoints


def min_jerk(s: float) -> float:
    """Minimum-jerk time scaling: 0 -> 0 and 1 -> 1 with zero velocity and acceleration."""
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass(frozen=True)
class ToolPose:
    """A top-down tool pose: position of the tool site and the jaws' squeeze angle."""

    pos: np.ndarray
    squeeze: float

    def moved(self, delta: np.ndarray) -> ToolPose:
        return ToolPose(self.pos + delta, self.squeeze)

    def at_height(self, z: float) -> ToolPose:
        return ToolPose(np.array([self.pos[0], self.pos[1], z]), self.squeeze)


@dataclass(frozen=True)
class JointPath:
    """Joint waypoints (k, 7) passed through in `duration` seconds along a min-jerk profile."""

    waypoints: np.ndarray
    duration: float

    def at(self, t: float) -> np.ndarray:
        """Joint targets at time t (clamped to the ends)."""
        if self.duration <= 0.0 or len(self.waypoints) == 1:
            return self.waypoints[-1].copy()
        u = min_jerk(t / self.duration) * (len(self.waypoints) - 1)
        i = min(int(u), len(self.waypoints) - 2)
        frac = u - i
        return (1.0 - frac) * self.waypoints[i] + frac * self.waypoints[i + 1]

    @property
    def end(self) -> np.ndarray:
        return self.waypoints[-1].copy()


def line(
    ik: ArmIk,
    start: ToolPose,
    goal: ToolPose,
    q_start: np.ndarray,
    speed: float = 0.25,
    turn_speed: float = 1.5,
    min_duration: float = 0.3,
) -> JointPath:
    """Joint path that moves the tool along the straight segment start -> goal.

    The squeeze angle turns the short way round; `speed` (m/s) and `turn_speed` (rad/s) are
    the average rates, so the min-jerk peak is 1.875 times higher.
    """
    distance = float(np.linalg.norm(goal.pos - start.pos))
    turn = wrap(goal.squeeze - start.squeeze)
    steps = max(1, math.ceil(distance / PATH_STEP), math.ceil(abs(turn) / ANGLE_STEP))
    waypoints = [np.asarray(q_start, dtype=float).copy()]
    q = waypoints[0]
    for k in range(1, steps + 1):
        s = k / steps
        pos = (1.0 - s) * start.pos + s * goal.pos
        q = ik.solve(pos, tool_down(start.squeeze + s * turn), q).q
        waypoints.append(q)
    duration = max(min_duration, distance / speed, abs(turn) / turn_speed)
    return JointPath(np.array(waypoints), duration)
