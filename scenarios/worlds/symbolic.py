"""The symbolic world: a placement's result is the action's successor, perceived exactly."""

from __future__ import annotations

from ppbr.blocks import Action, Canonical, canonical
from scenarios.worlds.base import Perceived, PlacementPlan, SamplesFn, TickFn, WorldInfo


class SymbolicWorld:
    """The block world without physics."""

    kind = "symbolic"

    def __init__(self) -> None:
        self.state: Canonical = ()

    def begin(self, start: Canonical, on_tick: TickFn | None, tick_hz: float | None,
              on_samples: SamplesFn | None = None) -> WorldInfo:
        self.state = canonical(start)
        return WorldInfo(self.kind)

    def plan(self, actor: str, action: Action, state: Canonical) -> PlacementPlan:
        return PlacementPlan(actor, action)

    def execute(self, plan: PlacementPlan) -> float | None:
        self.state = self.outcome(plan)
        return None

    def outcome(self, plan: PlacementPlan) -> Canonical:
        """The state a plan leaves: its successor (a subclass may model slips)."""
        return plan.action.successor

    def perceive(self) -> Perceived:
        return Perceived(self.state)

    def sim_time(self) -> float | None:
        return None

    def end(self) -> WorldInfo:
        return WorldInfo(self.kind)
