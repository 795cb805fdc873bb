"""Exception types of the symbolic block world (ValueErrors: they flag bad inputs)."""

from __future__ import annotations


class BlocksError(ValueError):
    """Base class of every error the block world raises on purpose."""


class StructureError(BlocksError):
    """A set of cells that is not a valid structure: bad cells, unsupported, disconnected."""


class PlacementError(BlocksError):
    """A placement that the support rule forbids, or an unknown quotient action."""


class GoalError(BlocksError):
    """An unknown goal name, or a goal set whose goals differ in size."""
