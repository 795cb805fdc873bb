"""The small interface between the turn loop and a world.

A turn is: `plan` (which block goes to which cell for a quotient action; may refuse before any
motion), `execute` (carry it out), `perceive` (read the structure back). The loop learns what
happened only from `perceive`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from ppbr.blocks import Action, Canonical, Cell

TickFn = Callable[[Any], None]
"""Called with the physics (a `sim.world.World`) at the observers' sampling rate."""
SamplesFn = Callable[[Any, Any], None]
"""Called with the physics and a batch of `sim.world.Samples` from open-loop runs."""


@dataclass(frozen=True)
class PlacementPlan:
    """One placement about to happen: the action, and where it will go in this world."""

    actor: str
    action: Action
    block: str | None = None
    cell: Cell | None = None


@dataclass(frozen=True)
class Perceived:
    """What the robot's input reports after a turn: a canonical state, or faults by block."""

    state: Canonical | None
    faults: tuple[tuple[str, str], ...] = ()

    @property
    def ok(self) -> bool:
        return self.state is not None and not self.faults


@dataclass(frozen=True)
class WorldInfo:
    """What a world tells the loop and its observers when an episode begins and ends."""

    kind: str
    physics: Any = None
    seed: int | None = None
    anchor: tuple[float, float, float] | None = None
    extra: dict[str, Any] = field(default_factory=dict)


class TurnWorld(Protocol):
    """A place where blocks are put and looked at."""

    kind: str

    def begin(self, start: Canonical, on_tick: TickFn | None, tick_hz: float | None,
              on_samples: SamplesFn | None = None) -> WorldInfo:
        """Set up an episode from a start state; call `on_tick` at `tick_hz` (physics only),
        and `on_samples`, if given, with the samples of the `tick_hz` steps in open-loop runs,
        in batches, each before the world returns from the call that stepped it (see
        `sim.world.World.add_listener`)."""
        ...

    def plan(self, actor: str, action: Action, state: Canonical) -> PlacementPlan:
        """Choose the block and cell; raise a typed error if the actor cannot place it."""
        ...

    def execute(self, plan: PlacementPlan) -> float | None:
        """Carry the plan out; returns the placement error (mm) where the world measures one."""
        ...

    def perceive(self) -> Perceived:
        """Read the structure back."""
        ...

    def sim_time(self) -> float | None:
        """Simulated seconds so far (None: no physics)."""
        ...

    def end(self) -> WorldInfo:
        """After the last turn: fields the result adds (seed, anchor, warnings, ...)."""
        ...
