"""The one turn loop: perception is the robot's only input, in either world."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cache

import numpy as np
import pytest

from ppbr.blocks import Action, Canonical, action_by_label, actions, canonical
from scenarios.events import DecisionMade, EpisodeEnded, EpisodeStarted, PlacementDone
from scenarios.loop import play
from scenarios.observers import ProgressObserver
from scenarios.records import EpisodeSetup
from scenarios.worlds import PlacementPlan, SymbolicWorld

SETUP = EpisodeSetup(goals=("T", "L"), true_goal="T", prior={"T": 0.2, "L": 0.8},
                     human="h2", robot="ppbr", robot_options={"prefer": ("up",)})
@cache
def _partial_up():  # built by a test, not at import
    return canonical([(0, 0, 0), (0, 0, 1)])




class SlippingWorld(SymbolicWorld):
    """A symbolic world whose human hand slips on its n-th placement: the block lands as
    another action's successor (or as two blocks at once)."""

    def __init__(self, slip_on: int, slip: str) -> None:
        super().__init__()
        self.slip_on, self.slip, self.human_turns = slip_on, slip, 0

    def outcome(self, plan: PlacementPlan) -> Canonical:
        if plan.actor != "human":
            return plan.action.successor
        self.human_turns += 1
        if self.human_turns != self.slip_on:
            return plan.action.successor
        if self.slip == "two blocks":
            after = plan.action.successor
            return actions(after)[0].successor
        others = [a for a in actions(self.state) if a.label != plan.action.label]
        return next(a for a in others if a.label == self.slip).successor


@dataclass
class Events:
    seen: list = field(default_factory=list)
    closed: int = 0

    def notify(self, event: object) -> None:
        self.seen.append(event)

    def close(self) -> None:
        self.closed += 1


def test_the_robot_answers_the_perceived_action_and_the_record_shows_both() -> None:
    # The pedagogic human who wants T plays `side` at PartialUp; the hand slips and the block
    # lands `up`. The robot must read `up` (the L signal), not the human's intent.
    world = SlippingWorld(slip_on=2, slip="up")
    result = play(SETUP, world, seed=0)
    third = result.steps[2]
    assert (third.actor, third.intended_action, third.action) == ("human", "side", "up")
    assert "meant 'side', perceived 'up'" in third.reason
    reply = result.steps[3]
    assert reply.r3_posterior == pytest.approx({"T": 0.0, "L": 1.0})  # read as L's signal
    honest = play(SETUP, SymbolicWorld(), seed=0)
    assert honest.steps[3].r3_posterior == pytest.approx({"T": 1.0, "L": 0.0})
    assert result.built_goal == "L" and not result.success
    assert not result.perceived_matches_intended and honest.perceived_matches_intended
    row = result.to_json()["steps"][2]
    assert (row["intended_action"], row["action"]) == ("side", "up")


def test_a_change_that_is_not_one_placement_makes_the_robot_abstain() -> None:
    # The human's first block comes down as two: no single placement from the empty table.
    world = SlippingWorld(slip_on=1, slip="two blocks")
    result = play(SETUP, world, seed=0)
    human, robot = result.steps[0], result.steps[1]
    assert (human.actor, human.action, human.intended_action) == ("human", None, "place")
    assert len(human.state_after) == len(human.state_before) + 2
    assert (robot.actor, robot.decision, robot.action) == ("robot", "abstain", None)
    assert "not one placement" in robot.reason
    assert result.abstentions == 1 and result.status == "ok"
    assert len(result.final_state) == 4


def test_every_event_reaches_the_observers_and_each_is_closed_once() -> None:
    first, second = Events(), Events()
    result = play(SETUP, SymbolicWorld(), seed=0, observers=[first, second])
    for events in (first, second):
        kinds = [type(e).__name__ for e in events.seen]
        assert kinds[0] == "EpisodeStarted" and kinds[-1] == "EpisodeEnded"
        assert sum(isinstance(e, PlacementDone) for e in events.seen) == len(result.steps) == 4
        assert sum(isinstance(e, DecisionMade) for e in events.seen) == 2
        assert events.closed == 1
    started = first.seen[0]
    assert isinstance(started, EpisodeStarted) and started.size == 4
    ended = first.seen[-1]
    assert isinstance(ended, EpisodeEnded) and ended.result == result


def test_an_unexpected_error_is_an_error_with_its_traceback_and_observers_close() -> None:
    class Broken(SymbolicWorld):
        def execute(self, plan: PlacementPlan) -> float | None:
            if plan.actor == "robot":
                raise ZeroDivisionError("bug")
            return super().execute(plan)

    events = Events()
    result = play(SETUP, Broken(), seed=0, observers=[events])
    assert result.status == "error" and result.error is not None
    assert result.error["type"] == "ZeroDivisionError" and "Traceback" in result.error["traceback"]
    assert result.error["where"] == "step 1 (robot)"
    assert events.closed == 1
    with pytest.raises(ZeroDivisionError):
        play(SETUP, Broken(), seed=0, strict=True)


@pytest.mark.parametrize("disguise", ["ctypes", "context"])
def test_an_interrupt_in_disguise_is_an_interrupt(disguise: str) -> None:
    """A SIGINT that lands while ctypes converts a call's arguments (EGL's, as a frame
    renders) comes as an ArgumentError naming it; one while something else fails comes as
    that failure's context. Either way the episode was interrupted, and play says so."""
    import ctypes

    class Stopped(SymbolicWorld):
        def execute(self, plan: PlacementPlan) -> float | None:
            if plan.actor == "robot":
                if disguise == "ctypes":
                    raise ctypes.ArgumentError("argument 1: KeyboardInterrupt: ")
                try:
                    raise KeyboardInterrupt
                except KeyboardInterrupt:
                    raise OSError("closing the file failed") from None
            return super().execute(plan)

    events = Events()
    with pytest.raises(KeyboardInterrupt):
        play(SETUP, Stopped(), seed=0, observers=[events])
    ended = next(e for e in events.seen if isinstance(e, EpisodeEnded)).result
    assert ended.status == "interrupted" and ended.error is not None
    assert ended.error["type"] == "KeyboardInterrupt"
    assert ended.error["where"] == "step 1 (robot)"
    assert events.closed == 1


def test_a_typed_world_fault_is_a_fault_without_traceback() -> None:
    from planner.errors import UnreachableTarget

    class Unreachable(SymbolicWorld):
        def plan(self, actor: str, action: Action, state: Canonical) -> PlacementPlan:
            if actor == "robot":
                raise UnreachableTarget("no room")
            return super().plan(actor, action, state)

    seen: list[str] = []
    progress = ProgressObserver(lambda done, total, text: seen.append(text))
    result = play(SETUP, Unreachable(), seed=0, observers=[progress])
    assert seen[-1] == "robot: up FAILED"
    assert result.status == "fault" and result.error is not None
    assert "traceback" not in result.error and result.error["type"] == "UnreachableTarget"
    last = result.steps[-1]
    assert (last.actor, last.decision, last.intended_action, last.action) == (
        "robot", "fault", "up", None)
    json.dumps(result.to_json(), allow_nan=False)


def test_choose_cell_is_the_realizing_cell_nearest_the_workspace_centre() -> None:
    from scenarios.worlds.physical import choose_cell
    from sim.perception import LatticeFrame

    # A column at the workspace centre: `side` has four realizing cells; the one kept is
    # nearest the centre (0.5, 0), i.e. ties broken by the cell tuple, and inside the bounds.
    side = action_by_label(_partial_up(), "side")
    centred = LatticeFrame.on_table(0.5, 0.0, 0.0)
    column = frozenset({(0, 0, 0), (0, 0, 1)})
    assert choose_cell(centred, column, side.successor) == (-1, 0, 0)
    # Anchored at the workspace's +x edge, the cell towards the centre (-x) wins.
    edge = LatticeFrame.on_table(0.65, 0.0, 0.0)
    assert choose_cell(edge, column, side.successor) == (-1, 0, 0)
    # Anchored at the -y edge and turned 90 deg: the cell along +y in the world is local -x.
    turned = LatticeFrame.on_table(0.5, -0.15, np.pi / 2)
    assert choose_cell(turned, column, side.successor) == (1, 0, 0)
    up = action_by_label(_partial_up(), "up")
    assert choose_cell(centred, column, up.successor) == (0, 0, 2)


def test_choose_cell_refuses_an_action_of_another_structure() -> None:
    from scenarios.errors import NotOnePlacement
    from scenarios.worlds.physical import choose_cell
    from sim.perception import LatticeFrame

    frame = LatticeFrame.on_table(0.5, 0.0, 0.0)
    with pytest.raises(NotOnePlacement):
        choose_cell(frame, frozenset({(0, 0, 0)}), canonical([(0, 0, 0), (1, 0, 0), (2, 0, 0)]))


class _Sampler:
    """An observer that asks for physics ticks, and says whether it takes batches of them."""

    tick_hz = 60.0

    def __init__(self, takes_samples: bool) -> None:
        self.takes_samples = takes_samples
        self.batches = self.singles = 0
        self.times: list[float] = []
        self.heard: list[float] = []  # the physics' time at each sample and each other event
        self._physics: object = None

    def notify(self, event: object) -> None:
        from scenarios.events import EpisodeStarted, PhysicsTick

        if isinstance(event, PhysicsTick):
            if event.samples is not None:
                self.batches += 1
                self.times.extend(event.samples.times.tolist())
                self.heard.extend(event.samples.times.tolist())
            else:
                self.singles += 1
                self.times.append(event.physics.time)
                self.heard.append(event.physics.time)
            return
        if isinstance(event, EpisodeStarted):
            self._physics = event.physics
        if self._physics is not None:
            self.heard.append(self._physics.time)  # type: ignore[attr-defined]

    def close(self) -> None:
        return None


@pytest.mark.slow
def test_ticks_come_in_batches_only_where_every_ticked_observer_takes_them() -> None:
    """The arm's paths and the hand's segments hand their samples over in batches, at the same
    times as one tick a sample, each batch before the loop's next event (so an observer hears
    the physics' time run forward); an observer that takes no batches beside one that does
    gets single ticks, and so does its neighbour."""
    from scenarios.worlds.physical import PhysicalWorld

    def ticks(*observers: _Sampler) -> None:
        play(SETUP, PhysicalWorld(seed=0, anchor_xy=(0.55, 0.0), anchor_yaw=0.0),
             observers=observers)

    batched, single = _Sampler(True), _Sampler(False)
    ticks(batched)
    ticks(single)
    assert batched.batches > 8 and single.batches == 0
    assert batched.times == single.times  # the same samples, one tick each or in batches
    assert batched.heard == sorted(batched.heard)
    both = (_Sampler(True), _Sampler(False))
    ticks(*both)
    assert both[0].batches == both[1].batches == 0


@pytest.mark.slow
def test_the_physical_world_hands_its_samples_over_before_execute_returns() -> None:
    """After a placement, the observers' samples run up to the physics' present (within one
    sample's interval), so the loop's next event comes after them; perceiving (step by step)
    keeps them so."""
    from scenarios.worlds.physical import PhysicalWorld

    world = PhysicalWorld(seed=0, anchor_xy=(0.55, 0.0), anchor_yaw=0.0)
    times: list[float] = []
    info = world.begin((), lambda physics: times.append(physics.time), 60.0,
                       lambda physics, samples: times.extend(samples.times.tolist()))
    physics = info.physics
    assert physics is not None
    interval = 1.0 / 60.0 + physics.timestep
    plan = world.plan("human", action_by_label((), "place"), ())
    world.execute(plan)
    assert times and physics.time - times[-1] <= interval
    world.perceive()
    assert physics.time - times[-1] <= interval
    assert times == sorted(times)
