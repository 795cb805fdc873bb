"""Typed failures of the planner: every way a placement can go wrong has its own class."""

from __future__ import annotations


class PlannerError(Exception):
    """Base class of every planner failure."""


class UnreachableTarget(PlannerError):
    """No joint configuration reaches the pose (limits, collisions, or no free grasp axis)."""


class GraspLost(PlannerError):
    """The block is not (or no longer) held between the jaws."""


class BlockFell(PlannerError):
    """A block toppled or was knocked out of place during the placement."""


class PlacementMissed(PlannerError):
    """The block settled, but not on its target pose."""


class SuctionLost(GraspLost):
    """The vacuum cup dropped the cube, or holds it off-centre or tilted (a misaligned cup)."""
