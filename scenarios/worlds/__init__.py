"""The worlds the turn loop plays in: symbolic (the successor is the result) and physical."""

from scenarios.worlds.base import Perceived, PlacementPlan, TurnWorld, WorldInfo
from scenarios.worlds.symbolic import SymbolicWorld

__all__ = ["Perceived", "PlacementPlan", "SymbolicWorld", "TurnWorld", "WorldInfo"]
