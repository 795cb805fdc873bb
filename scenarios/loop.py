"""The one turn loop, for every world and every runner.

The human places first, then the robot, alternately, until the structure has the goals' size.
Each turn the acting player chooses a quotient action, the world carries it out, and the loop
reads the new structure back from the world. The robot updates its belief from the *perceived*
change, labelled from the cells alone; the human's intent is recorded beside it and never
reaches the robot (SPEC §3). A perceived change that is not one placement makes the robot
abstain; a perception fault or a typed world failure ends the episode, the robot abstaining,
with the reason recorded.

Seeded: the players draw from `numpy.random.default_rng(seed)` in the same order in every
world, so an episode without faults gives the same sequence symbolically and in physics.
"""

from __future__ import annotations

import ctypes
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.errors import PlannerError
from ppbr.blocks import Action, Canonical, action_for_successor, canonical, goal_set
from ppbr.policies import Human, Robot, RobotDecision, make_human, make_robot
from scenarios.errors import EpisodeError, NoProgress, PerceptionFault
from scenarios.events import (
    Bus,
    DecisionMade,
    EpisodeEnded,
    EpisodeStarted,
    FaultRaised,
    Observer,
    PhysicsTick,
    PlacementDone,
    PlacementStarted,
)
from scenarios.records import EpisodeResult, EpisodeSetup, StepRecord
from scenarios.worlds.base import Perceived, PlacementPlan, TurnWorld, WorldInfo
from sim.errors import SimError

TURNS_PER_BLOCK = 3
"""An episode that takes more turns than this times the goal size makes no progress: a fault."""


FAULTS: tuple[type[BaseException], ...] = (PlannerError, SimError, EpisodeError)
"""Failures the loop records as `fault`; anything else is an `error` with its traceback."""


@dataclass
class _Progress:
    """The episode so far (the loop's own bookkeeping)."""

    state: Canonical
    belief: dict[str, float]
    size: int
    steps: list[StepRecord] = field(default_factory=list)
    faults: list[dict[str, Any]] = field(default_factory=list)
    where: str = "setup"
    abstentions: int = 0
    mismatches: int = 0


def players(setup: EpisodeSetup) -> tuple[Human, Robot]:
    """The setup's human and robot models (the oracle robot is told the true goal)."""
    model = dict(setup.model)
    human = make_human(setup.human, setup.goals, setup.true_goal,
                       **{**model, **dict(setup.human_options)})
    robot_options = {**model, **dict(setup.robot_options)}
    if setup.robot == "oracle":
        robot_options.setdefault("true_goal", setup.true_goal)
    return human, make_robot(setup.robot, setup.goals, setup.prior, **robot_options)


def play(
    setup: EpisodeSetup,
    world: TurnWorld,
    *,
    seed: int | Sequence[int] = 0,
    observers: Sequence[Observer] = (),
    strict: bool = False,
) -> EpisodeResult:
    """Play one episode in `world`; never raises for typed faults (see the result's status).

    With `strict`, unexpected exceptions propagate (after the observers are closed) instead
    of becoming an `error` status: the symbolic sweeps want bad input to surface.
    """
    names, forms = goal_set(setup.goals)
    size = len(forms[0])
    wall0 = time.perf_counter()
    bus = Bus(observers)
    human, robot = players(setup)
    rng = np.random.default_rng(seed)
    run = _Progress(state=canonical(setup.start), belief=dict(robot.belief), size=size)
    status, error = "ok", None
    info = WorldInfo(world.kind)
    raised: BaseException | None = None
    try:
        hz = _tick_hz(bus)
        on_tick = _ticker(bus) if hz else None
        on_samples = _sampler(bus) if hz and _all_take_samples(bus) else None
        info = world.begin(run.state, on_tick, hz, on_samples)
        bus.emit(EpisodeStarted(setup, world.kind, size, info.physics, info.seed, info.anchor))
        _turns(run, setup, world, bus, human, robot, rng, size)
    except FAULTS as exc:
        status = "fault"
        error = {"where": run.where, "type": type(exc).__name__, "message": str(exc)}
    except KeyboardInterrupt as exc:
        status, raised = "interrupted", exc
    except Exception as exc:
        if _is_interrupt(exc):
            status, raised = "interrupted", KeyboardInterrupt()
            raised.__cause__ = exc
        else:
            status = "error"
            error = {"where": run.where, "type": type(exc).__name__, "message": str(exc),
                     "traceback": traceback.format_exc()}
            if strict:
                raised = exc
    if status == "interrupted":
        error = {"where": run.where, "type": "KeyboardInterrupt", "message": "interrupted"}
    if error is not None:
        bus.emit(FaultRaised(len(run.steps), _actor(run.where), status, error["type"],
                             error["message"]))
    try:
        end = world.end()
    except Exception:  # the result matters more than the world's closing remarks
        end = info
    built = next((n for n, f in zip(names, forms, strict=True) if f == run.state), None)
    result = EpisodeResult(
        world=world.kind,
        scenario=setup.name,
        goals=names,
        true_goal=setup.true_goal,
        prior=dict(setup.prior),
        human=setup.human,
        robot=setup.robot,
        model=dict(setup.model),
        steps=tuple(run.steps),
        final_state=run.state,
        built_goal=built,
        success=status == "ok" and built == setup.true_goal,
        status=status,
        abstentions=run.abstentions,
        perceived_matches_intended=run.mismatches == 0,
        sim_seconds=world.sim_time() or 0.0,
        wall_seconds=time.perf_counter() - wall0,
        faults=tuple(run.faults),
        error=error,
        **end.extra,
    )
    try:
        bus.emit(EpisodeEnded(result))
    finally:
        bus.close()
    if raised is not None:
        raise raised
    return result


def _is_interrupt(exc: BaseException) -> bool:
    """Whether an exception stands for an interrupt: one raised while handling it, or
    ctypes' report of one. A signal handler's KeyboardInterrupt raised while ctypes converts
    a call's arguments (in EGL's calls while a frame renders) reaches us as an ArgumentError
    that only names it, and the handler fires once: the run was stopped all the same."""
    seen: BaseException | None = exc
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt) or (
                isinstance(seen, ctypes.ArgumentError) and "KeyboardInterrupt" in str(seen)):
            return True
        seen = seen.__cause__ or seen.__context__
    return False


def _ticker(bus: Bus) -> Callable[[Any], None]:
    """The physics listener: the PhysicsTick event made once per world (it runs at every
    sample, and the event only names the world)."""
    made: list[PhysicsTick] = []

    def on_tick(physics: Any) -> None:
        if not made or made[0].physics is not physics:
            made[:] = [PhysicsTick(physics)]
        bus.emit(made[0])

    return on_tick


def _sampler(bus: Bus) -> Callable[[Any, Any], None]:
    """The listener of open-loop runs: one PhysicsTick with their samples."""

    def on_samples(physics: Any, samples: Any) -> None:
        bus.emit(PhysicsTick(physics, samples))

    return on_samples


def _all_take_samples(bus: Bus) -> bool:
    """Whether every observer that asks for ticks takes them as `samples` too."""
    return all(getattr(o, "takes_samples", False) for o in bus.observers
               if getattr(o, "tick_hz", None))


def _tick_hz(bus: Bus) -> float | None:
    rates = [float(r) for r in (getattr(o, "tick_hz", None) for o in bus.observers) if r]
    return max(rates) if rates else None


def _actor(where: str) -> str:
    return "robot" if "(robot)" in where else "human"


def _turns(
    run: _Progress,
    setup: EpisodeSetup,
    world: TurnWorld,
    bus: Bus,
    human: Human,
    robot: Robot,
    rng: np.random.Generator,
    size: int,
) -> None:
    """Human, robot, human, ... until the structure has `size` blocks."""
    for _ in range(TURNS_PER_BLOCK * size):
        if len(run.state) >= size:
            return
        before = run.state
        run.where = f"step {len(run.steps)} (human)"
        wall = time.perf_counter()
        intent = human.act(before, dict(run.belief), rng)
        seen = _place(run, world, bus, "human", intent, wall, None)
        if len(run.state) >= size:
            return
        run.where = f"step {len(run.steps)} (robot)"
        wall = time.perf_counter()
        if seen is None:  # no single placement: the robot cannot read the human's action
            _abstain(run, bus, world, wall, f"the perceived change from {list(before)} to "
                     f"{list(run.state)} is not one placement")
            continue
        decision = robot.respond(before, seen, rng)
        run.belief = dict(decision.belief)
        bus.emit(DecisionMade(len(run.steps), decision, dict(run.belief)))
        if decision.action is None:
            _abstain(run, bus, world, wall, decision.reason, decision)
            continue
        _place(run, world, bus, "robot", decision.action, wall, decision)
    if len(run.state) < size:
        raise NoProgress(f"{TURNS_PER_BLOCK * size} turns and the structure has "
                         f"{len(run.state)} of {size} blocks")


def _place(
    run: _Progress,
    world: TurnWorld,
    bus: Bus,
    actor: str,
    intent: Action,
    wall: float,
    decision: RobotDecision | None,
) -> Action | None:
    """One placement, perceived; returns the perceived action (None: not one placement)."""
    before = run.state
    plan: PlacementPlan | None = None
    try:
        plan = world.plan(actor, intent, before)
        bus.emit(PlacementStarted(len(run.steps), actor, intent.label, plan.block, plan.cell))
        error_mm = world.execute(plan)
        seen = world.perceive()
        if not seen.ok:
            run.faults.extend({"step": len(run.steps), "block": b, "fault": f}
                              for b, f in seen.faults)
            raise PerceptionFault("perception faults: "
                                  + ", ".join(f"{b}: {f}" for b, f in sorted(seen.faults)))
    except FAULTS as exc:
        _record(run, bus, world, actor, None, intent.label, before, "fault", wall, decision,
                reason=f"{type(exc).__name__}: {exc}", plan=plan)
        if actor == "human":  # the robot cannot read the structure: it abstains, saying why
            _abstain(run, bus, world, time.perf_counter(), f"{type(exc).__name__}: {exc}")
        raise
    assert seen.state is not None
    perceived = _perceived_action(before, seen)
    run.state = seen.state
    if perceived is None or perceived.label != intent.label:
        run.mismatches += 1
    reason = decision.reason if decision is not None else ""
    if perceived is None:
        reason = f"perceived {list(seen.state)}: not one placement from {list(before)}"
    elif perceived.label != intent.label:
        reason = f"meant {intent.label!r}, perceived {perceived.label!r}" + (
            f"; {reason}" if reason else "")
    _record(run, bus, world, actor, perceived.label if perceived else None, intent.label,
            before, "place", wall, decision, reason=reason, plan=plan, error_mm=error_mm)
    return perceived


def _perceived_action(before: Canonical, seen: Perceived) -> Action | None:
    """The one-placement change between two perceived structures, labelled from the cells."""
    assert seen.state is not None
    return action_for_successor(before, seen.state)


def _abstain(
    run: _Progress,
    bus: Bus,
    world: TurnWorld,
    wall: float,
    reason: str,
    decision: RobotDecision | None = None,
) -> None:
    run.abstentions += 1
    text = reason if reason.startswith("abstain") else f"abstain: {reason}"
    _record(run, bus, world, "robot", None, None, run.state, "abstain", wall, decision,
            reason=text)


def _record(
    run: _Progress,
    bus: Bus,
    world: TurnWorld,
    actor: str,
    action: str | None,
    intended: str | None,
    before: Canonical,
    decision_kind: str,
    wall: float,
    decision: RobotDecision | None,
    *,
    reason: str = "",
    plan: PlacementPlan | None = None,
    error_mm: float | None = None,
) -> None:
    physical = world.kind != "symbolic"
    record = StepRecord(
        step=len(run.steps),
        actor=actor,
        action=action,
        intended_action=intended,
        state_before=before,
        state_after=run.state,
        decision=decision_kind,
        r1_posterior=dict(decision.r1_posterior) if decision else None,
        r3_posterior=dict(decision.r3_posterior) if decision else None,
        belief=dict(run.belief),
        off_model=bool(decision.off_model) if decision else False,
        reason=reason,
        block=plan.block if plan else None,
        cell=plan.cell if plan else None,
        placement_error_mm=error_mm,
        sim_time=world.sim_time() if physical else None,
        wall_s=time.perf_counter() - wall if physical else None,
    )
    run.steps.append(record)
    bus.emit(PlacementDone(record, run.state, run.size))
