"""Typed events of the turn loop, and the observers that receive them.

Outputs (the Rerun recorder, the video writer, the progress line) are observers: the loop
hands each event to every observer in order, and nothing else calls them. An observer never
reaches into the loop's or the world's private state; what it needs travels in the event.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from ppbr.policies import RobotDecision
from scenarios.records import EpisodeResult, EpisodeSetup, StepRecord


@dataclass(frozen=True)
class EpisodeStarted:
    """Before the first turn. `physics` is the `sim.world.World` of a physical episode."""

    setup: EpisodeSetup
    world: str
    size: int
    """Blocks in a finished structure (the goals' size)."""
    physics: Any = None
    seed: int | None = None
    """Physical episodes: the world's seed."""
    anchor: tuple[float, float, float] | None = None
    """Physical episodes: where the first block goes (x, y in metres, yaw in radians)."""


@dataclass(frozen=True)
class PhysicsTick:
    """The physics advanced; `physics` is the `sim.world.World` (read model, data, time).

    Where every observer that asks for ticks `takes_samples`, open-loop runs of the physics
    (the arm along a path, the hand along a segment, a wait) tick in batches, with `samples`
    holding the states at the observers' steps in them (`sim.world.Samples`): once the world
    holds `sim.world.HELD_SAMPLES` of them, and at the end of each placement, before the
    loop's next event; otherwise, and always where `samples` is None,
    `physics.data` is the sample."""

    physics: Any
    samples: Any = None


@dataclass(frozen=True)
class PlacementStarted:
    """An actor is about to place a block for a quotient action."""

    step: int
    actor: str
    action: str
    block: str | None = None
    cell: tuple[int, int, int] | None = None


@dataclass(frozen=True)
class PlacementDone:
    """A turn is over (placed, abstained or failed) and perceived: its record."""

    record: StepRecord
    state: tuple[tuple[int, int, int], ...]
    size: int


@dataclass(frozen=True)
class DecisionMade:
    """The robot updated its belief from the perceived human action and chose."""

    step: int
    decision: RobotDecision
    belief: dict[str, float]


@dataclass(frozen=True)
class FaultRaised:
    """The world failed (typed fault) or the loop hit an unexpected error."""

    step: int
    actor: str
    kind: str  # "fault" | "error" | "interrupted"
    type: str
    message: str


@dataclass(frozen=True)
class EpisodeEnded:
    """After the last turn, whatever happened: the result."""

    result: EpisodeResult


Event = (
    EpisodeStarted | PhysicsTick | PlacementStarted | PlacementDone | DecisionMade | FaultRaised
    | EpisodeEnded
)


class Observer(Protocol):
    """Receives every event of an episode; `close` is called once, after `EpisodeEnded`."""

    def notify(self, event: Event) -> None: ...

    def close(self) -> None: ...


class Bus:
    """Hands events to observers in order; closes them all, even if one fails."""

    def __init__(self, observers: Sequence[Observer] = ()) -> None:
        self.observers = list(observers)

    def emit(self, event: Event) -> None:
        for observer in self.observers:
            observer.notify(event)

    def close(self) -> None:
        errors: list[BaseException] = []
        for observer in self.observers:
            try:
                observer.close()
            except Exception as exc:  # close the others, then report the first
                errors.append(exc)
        if errors:
            raise errors[0]
