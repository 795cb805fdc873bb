"""Typed reasons the turn loop itself ends an episode (beside `planner` and `sim` errors)."""

from __future__ import annotations


class EpisodeError(RuntimeError):
    """Base of the loop's own typed faults."""


class PerceptionFault(EpisodeError):
    """Perception reported blocks it cannot map to the lattice."""


class NoProgress(EpisodeError):
    """The structure stopped growing (placements perceived as no placement, turn after turn)."""


class NotOnePlacement(EpisodeError):
    """A quotient action that no cell of the perceived structure realises."""
