"""The physical episode: human (hand) and robot (arm) take turns in MuJoCo until the goal size.

Each turn the acting player's symbolic choice is turned into a physical target cell
(`ppbr.blocks.realizing_cells` in the anchor's lattice frame), placed in physics, and read
back through the perception shim (SPEC §3). The robot never sees the human's intent: it sees
the structure perception reports and infers the human's quotient action from it. A perception
fault, an unexplained change of the structure or a failed placement ends the episode with
the robot abstaining and the record saying where and why (SPEC §1, §3); an off-model human
action makes the robot abstain as its policy says. Whatever happens, the result is returned
and the recording is closed, so a run that fails part-way still leaves a readable record.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import math  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import asdict, dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Protocol  # noqa: E402

import numpy as np  # noqa: E402

from scenarios.scenario import Scenario  # noqa: E402

Cell = tuple[int, int, int]
ProgressFn = Callable[[int, int, str], None]
"""progress(placements done, placements in all, text)."""

ROBOT_LABELS: dict[str, str] = {
    "ppbr": "PPBR (R3)",
    "ioc": "IOC (R1)",
    "oracle": "oracle",
    "prior-only": "prior-only",
}


class EpisodeError(RuntimeError):
    """Base of the typed reasons an episode stops early."""


class PerceptionFault(EpisodeError):
    """Perception reported blocks it cannot map to the lattice."""


class UnexplainedChange(EpisodeError):
    """The perceived structure is not the state one placement should have produced."""


@dataclass(frozen=True)
class StepRecord:
    """One placement turn (or abstention), as the JSON lists it."""

    step: int
    actor: str  # "human" | "robot"
    action: str | None  # the quotient action's label; None: abstained
    state_before: list[list[int]]
    state_after: list[list[int]]
    decision: str  # "place" | "abstain" | "fault" (decided, but physics failed)
    r1_posterior: dict[str, float] | None = None
    r3_posterior: dict[str, float] | None = None
    belief: dict[str, float] | None = None
    off_model: bool = False
    reason: str = ""
    block: str | None = None
    cell: list[int] | None = None
    placement_error_mm: float | None = None
    sim_time: float = 0.0
    wall_s: float = 0.0


@dataclass(frozen=True)
class EpisodeResult:
    """The outcome of one physical episode."""

    scenario: str
    robot: str
    human: str
    goals: list[str]
    true_goal: str
    prior: dict[str, float]
    seed: int
    anchor: dict[str, float]
    robot_placer: str
    steps: list[StepRecord]
    final_state: list[list[int]]
    built_goal: str | None
    success: bool
    status: str  # "ok" | "abstained" | "fault" | "error"
    sim_seconds: float
    wall_seconds: float
    faults: list[dict[str, Any]] = field(default_factory=list)
    error: dict[str, str] | None = None
    files: dict[str, str] = field(default_factory=dict)
    model: dict[str, Any] = field(default_factory=dict)
    """beta_h, beta_r, convention, gamma of both players (JSON writes inf as "inf")."""
    mujoco_warnings: dict[str, int] = field(default_factory=dict)
    """MuJoCo's warning counters (bad qacc, full contact buffer, ...) that fired, if any."""

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (keys: steps, built_goal, success, ... as the issue lists)."""
        out = asdict(self)
        out["model"] = {k: _finite(v) if isinstance(v, float) else v for k, v in self.model.items()}
        return out


def _finite(value: float) -> float | str:
    return value if math.isfinite(value) else str(value)


class RobotPlacer(Protocol):
    """Something that puts a robot block at a pose: the planner, or a flagged stand-in."""

    name: str

    def place(self, block_id: str, target_pos: np.ndarray, target_yaw: float) -> None: ...


# -- the world, observed every physics step ------------------------------------------------


def observed_world(path: str | Path | None = None) -> Any:
    """A `sim.world.World` whose `step` calls observers after every physics step."""
    import mujoco

    from sim.world import World

    class ObservedWorld(World):
        """The scene's world; recorders and video see every physics step."""

        observers: list[Callable[[Any], None]]

        def step(self, n: int = 1) -> None:
            observers = getattr(self, "observers", [])
            if not observers:
                mujoco.mj_step(self.model, self.data, nstep=n)
                return
            for _ in range(n):
                mujoco.mj_step(self.model, self.data)
                for observer in observers:
                    observer(self)

    world = ObservedWorld.load(path)
    world.observers = []  # type: ignore[attr-defined]
    return world


# -- placing blocks ------------------------------------------------------------------------


class _PlannerPlacer:
    name = "planner"

    def __init__(self, world: Any) -> None:
        from planner.pick_place import PickPlace

        self._world = world
        self._planner = PickPlace()

    def place(self, block_id: str, target_pos: np.ndarray, target_yaw: float) -> None:
        self._planner.place_block(self._world, block_id, target_pos, target_yaw)


def make_placer(world: Any) -> RobotPlacer:
    """The robot's placements: the planner's friction-grasp pick-and-place."""
    return _PlannerPlacer(world)


def _next_robot_block(world: Any) -> str:
    for block_id in world.block_ids("robot"):
        if world.on_supply(block_id):
            return block_id
    raise EpisodeError("the robot's supply is empty")


def choose_cell(frame: Any, structure: frozenset[Cell], successor: tuple[Cell, ...]) -> Cell:
    """The physical cell that realises a quotient action: nearest the workspace centre."""
    from ppbr.blocks import realizing_cells
    from sim.layout import STRUCTURE_BOUNDS, WORKSPACE

    cells = realizing_cells(structure, successor)
    if not cells:
        raise UnexplainedChange(f"{successor} is not one placement from {sorted(structure)}")
    centre = np.array([np.mean(WORKSPACE.x), np.mean(WORKSPACE.y)])
    inside = [c for c in cells if STRUCTURE_BOUNDS.contains(frame.cell_to_world(c)[0])]
    candidates = inside or cells
    # Distances rounded to 1 mm, so that perception noise in the frame never breaks a tie.
    return min(
        candidates,
        key=lambda c: (round(float(np.linalg.norm(frame.cell_to_world(c)[0][:2] - centre)), 3), c),
    )


# -- the runner ----------------------------------------------------------------------------


@dataclass
class _Turn:
    """Mutable bookkeeping of the episode in progress."""

    where: str = "setup"
    steps: list[StepRecord] = field(default_factory=list)
    actions: list[str] = field(default_factory=list)
    state: tuple[Cell, ...] = ()
    faults: list[dict[str, Any]] = field(default_factory=list)


def _warnings(world: Any) -> dict[str, int]:
    """Non-zero MuJoCo warning counters of the world's data, by warning name."""
    if world is None:
        return {}
    import mujoco

    counts = {
        name.removeprefix("mjWARN_").lower(): int(world.data.warning[int(value)].number)
        for name, value in mujoco.mjtWarning.__members__.items()
        if name != "mjNWARNING"
    }
    return {k: v for k, v in counts.items() if v}


def _cells(state: Any) -> list[list[int]]:
    return [list(map(int, c)) for c in state]


def _probabilities(belief: Any) -> dict[str, float] | None:
    return None if belief is None else {str(k): float(v) for k, v in dict(belief).items()}


class Episode:
    """One scenario in physics, with optional recording (.rrd) and video (.mp4)."""

    def __init__(
        self,
        scenario: Scenario,
        *,
        rrd_path: str | Path | None = None,
        video_path: str | Path | None = None,
        image_every: int = 500,
        progress: ProgressFn | None = None,
        policy_seed: int | tuple[int, ...] | None = None,
    ) -> None:
        self.scenario = scenario
        self.policy_seed = scenario.seed if policy_seed is None else policy_seed
        self.rrd_path = Path(rrd_path) if rrd_path else None
        self.video_path = Path(video_path) if video_path else None
        self.image_every = image_every
        self.progress = progress
        self._recorder: Any = None
        self._video: Any = None
        self._camera: Any = None

    # -- logging helpers ---------------------------------------------------------------
    def _event(self, text: str, level: str = "INFO") -> None:
        if self._recorder is not None:
            self._recorder.log_event(text, level)

    def _overlay(self, belief: dict[str, float], status: str, actions: list[str]) -> None:
        if self._video is None:
            return
        from scenarios.video import Overlay

        s = self.scenario
        self._video.overlay = Overlay(
            title=f"{ROBOT_LABELS.get(s.robot, s.robot)}   true goal: {s.true_goal}",
            belief=belief,
            true_goal=s.true_goal,
            actions=actions,
            status=status,
        )

    def _observe(self, world: Any) -> None:
        if self._video is not None:
            self._video.maybe_capture(world.data)
        if self._recorder is not None:
            self._recorder.record_step(world.data)
            if self._recorder.step_count % self.image_every == 1:
                if self._video is not None and self._video.last_frame is not None:
                    self._recorder.log_image(self._video.last_frame[::2, ::2])
                elif self._camera is not None:
                    self._recorder.log_image(self._camera.render(world.data))

    # -- the episode ---------------------------------------------------------------------
    def run(self) -> EpisodeResult:
        """Play the episode; never raises for physics or policy failures (see `status`)."""
        s = self.scenario
        wall0 = time.perf_counter()
        turn = _Turn()
        status, error, placer_name = "ok", None, "none"
        world: Any = None
        try:
            from ppbr.blocks import goal_set

            _, forms = goal_set(s.goals)
            self._goal_forms = dict(zip(s.goals, forms, strict=True))
            self._size = len(forms[0])
            world = observed_world()
            world.reset(s.seed)
            self._open_outputs(world)
            world.observers.append(self._observe)
            placer_name = self._play(world, turn)
            status = "ok" if len(turn.state) == self._size else "abstained"
        except EpisodeError as exc:
            status = "fault"
            error = {"where": turn.where, "type": type(exc).__name__, "message": str(exc)}
            self._event(f"FAULT during {turn.where}: {exc}", "ERROR")
        except Exception as exc:  # noqa: BLE001 - physics/planner errors end the episode
            planned = type(exc).__module__.startswith(("planner", "sim"))
            status = "fault" if planned else "error"
            error = {
                "where": turn.where,
                "type": type(exc).__name__,
                "message": str(exc),
            }
            if not planned:
                error["traceback"] = traceback.format_exc()
            self._event(f"{status.upper()} during {turn.where}: {type(exc).__name__}: {exc}",
                        "ERROR")
        finally:
            placer_name = getattr(self, "_placer_name", placer_name)
            self._close_outputs(turn, status, error)
        built = self._built_goal(turn.state)
        result = EpisodeResult(
            scenario=s.name,
            robot=s.robot,
            human=s.human,
            goals=list(s.goals),
            true_goal=s.true_goal,
            prior=s.prior_dict(),
            seed=s.seed,
            anchor=asdict(s.anchor_pose()),
            robot_placer=placer_name,
            steps=turn.steps,
            final_state=_cells(turn.state),
            built_goal=built,
            success=status == "ok" and built == s.true_goal,
            status=status,
            sim_seconds=float(world.time) if world is not None else 0.0,
            wall_seconds=time.perf_counter() - wall0,
            faults=turn.faults,
            error=error,
            files={
                k: str(v)
                for k, v in (("rrd", self.rrd_path), ("video", self.video_path))
                if v is not None
            },
            model={"beta_h": s.beta_h, "beta_r": s.beta_r, "convention": s.convention,
                   "gamma": s.gamma},
            mujoco_warnings=_warnings(world),
        )
        return result

    def _built_goal(self, state: tuple[Cell, ...]) -> str | None:
        from ppbr.blocks import canonical

        forms = getattr(self, "_goal_forms", {})
        form = canonical(state) if state else ()
        return next((g for g, f in forms.items() if f == form), None)

    def _open_outputs(self, world: Any) -> None:
        from scenarios.recording import Recorder
        from scenarios.video import Camera, VideoError, VideoWriter

        s = self.scenario
        if self.rrd_path is not None:
            self._recorder = Recorder(
                self.rrd_path,
                world.model,
                recording_id=f"{s.name}-{s.robot}-{s.seed}",
                goals=s.goals,
            )
            self._event(f"scenario {s.name}: robot {s.robot}, human {s.human}, "
                        f"true goal {s.true_goal}, prior {s.prior_dict()}, seed {s.seed}")
            if self.video_path is None:  # with a video, its frames are reused
                try:
                    self._camera = Camera(world.model, "front34", 320, 240)
                except VideoError as exc:
                    self._event(f"no camera images in this recording: {exc}", "WARN")
        if self.video_path is not None:
            self._video = VideoWriter(
                self.video_path, world.model, camera="front34", keep_clear=self._build_area()
            )
            self._overlay(self.scenario.prior_dict(), "starting", [])

    def _build_area(self) -> np.ndarray:
        """World points around the anchor that the video's info panel should not hide."""
        anchor = self.scenario.anchor_pose()
        reach = 3 * self.scenario.edge
        return np.array(
            [
                [anchor.x + dx, anchor.y + dy, z]
                for dx in np.linspace(-reach, reach, 5)
                for dy in np.linspace(-reach, reach, 5)
                for z in (0.0, 2 * reach / 3, reach)
            ]
        )

    def _close_outputs(self, turn: _Turn, status: str, error: dict[str, str] | None) -> None:
        built = self._built_goal(turn.state)
        true_goal = self.scenario.true_goal
        if error is not None:
            outcome = f"stopped ({status}) at {error['where']}: {error['type']}"
        elif built == true_goal:
            outcome = f"built {built}: the human's goal"
        else:
            outcome = f"built {built or 'no goal'}: NOT the human's goal {true_goal}"
        try:
            if self._video is not None:
                belief = next(
                    (st.belief for st in reversed(turn.steps) if st.belief), None
                ) or self.scenario.prior_dict()
                self._overlay(belief, outcome, turn.actions)
                self._video.hold(2.5)
        finally:
            try:
                if self._recorder is not None:
                    self._event(f"episode {outcome}", "INFO" if status == "ok" else "WARN")
                    self._recorder.close()
            finally:
                if self._camera is not None:
                    self._camera.close()
                if self._video is not None:
                    self._video.close()

    def _perceive(self, world: Any, frame: Any, anchor_xy: np.ndarray, turn: _Turn) -> Any:
        from sim.perception import perceive

        world.settle(2.0)
        seen = perceive(world, frame, near=anchor_xy) if frame is None else perceive(world, frame)
        if seen.faults:
            turn.faults.extend(
                {"step": len(turn.steps), "block": b, "fault": f} for b, f in seen.faults.items()
            )
            raise PerceptionFault(
                "perception faults: "
                + ", ".join(f"{b}: {f}" for b, f in sorted(seen.faults.items()))
            )
        return seen

    def _play(self, world: Any, turn: _Turn) -> str:
        """The turn loop, in the symbolic runner's order (same draws from the same rng)."""
        from ppbr.blocks import Action, action_for_successor
        from ppbr.policies import make_human, make_robot
        from sim.hand import Hand

        s = self.scenario
        rng = np.random.default_rng(self.policy_seed)
        model = {"beta_h": s.beta_h, "beta_r": s.beta_r, "convention": s.convention,
                 "gamma": s.gamma}
        human = make_human(s.human, s.goals, s.true_goal, **model, **dict(s.human_options))
        robot_opts = {**model, **dict(s.robot_options)}
        if s.robot == "oracle":
            robot_opts.setdefault("true_goal", s.true_goal)
        robot = make_robot(s.robot, s.goals, s.prior_dict(), **robot_opts)
        hand = Hand(world)
        placer = make_placer(world)
        self._placer_name = placer.name
        self._physical = _Physical(self, world, turn)
        belief = dict(robot.belief)
        while len(turn.state) < self._size:
            before = turn.state
            turn.where = f"step {len(turn.steps)} (human)"
            wall = time.perf_counter()
            intent = human.act(before, dict(belief), rng)
            block = hand.next_block()
            try:
                cell, error_mm = self._physical.place("human", block, intent, hand.place)
            except Exception as exc:
                self._fault_step(turn, "human", intent.label, block, wall, world, belief, None,
                                 exc)
                if isinstance(exc, EpisodeError):  # the robot cannot read the structure
                    self._abstain_step(turn, world, belief, f"{type(exc).__name__}: {exc}")
                raise
            seen = action_for_successor(before, turn.state) if before else intent
            assert seen is not None  # _Physical.place checked it
            self._after_placement(turn, "human", seen.label, before, block, cell, error_mm,
                                  wall, world, belief=belief)
            if len(turn.state) >= self._size:
                break
            turn.where = f"step {len(turn.steps)} (robot)"
            wall = time.perf_counter()
            decision = robot.respond(before, Action(seen.label, turn.state), rng)
            belief = _probabilities(decision.belief) or belief
            if self._recorder is not None:
                self._recorder.log_beliefs(decision.r1_posterior, decision.r3_posterior)
            reply = decision.action.label if decision.action else "abstain"
            self._event(f"robot belief {belief}; decides {reply}: {decision.reason}",
                        "WARN" if decision.action is None else "INFO")
            self._overlay(belief, f"robot decides: {reply}", turn.actions)
            if self._video is not None:
                self._video.hold(1.0)
            after_human = turn.state
            robot_block: str | None = None
            robot_cell: Cell | None = None
            robot_error: float | None = None
            if decision.action is not None:
                robot_block = _next_robot_block(world)
                try:
                    robot_cell, robot_error = self._physical.place(
                        "robot", robot_block, decision.action, placer.place
                    )
                except Exception as exc:
                    self._fault_step(turn, "robot", decision.action.label, robot_block, wall,
                                     world, belief, decision, exc)
                    raise
            label = decision.action.label if decision.action else None
            self._after_placement(
                turn, "robot", label, after_human, robot_block, robot_cell, robot_error, wall,
                world, belief=belief, decision=decision,
            )
        return placer.name

    def _fault_step(
        self,
        turn: _Turn,
        actor: str,
        label: str,
        block: str,
        wall: float,
        world: Any,
        belief: dict[str, float],
        decision: Any,
        exc: BaseException,
    ) -> None:
        """The step that failed in physics: what was decided and why it did not happen."""
        turn.steps.append(
            StepRecord(
                step=len(turn.steps),
                actor=actor,
                action=label,
                state_before=_cells(turn.state),
                state_after=_cells(turn.state),
                decision="fault",
                r1_posterior=_probabilities(decision.r1_posterior) if decision else None,
                r3_posterior=_probabilities(decision.r3_posterior) if decision else None,
                belief=dict(belief),
                off_model=bool(decision.off_model) if decision else False,
                reason=f"{type(exc).__name__}: {exc}",
                block=block,
                sim_time=float(world.time),
                wall_s=time.perf_counter() - wall,
            )
        )
        turn.actions.append(f"{actor}: {label} FAILED")

    def _abstain_step(
        self, turn: _Turn, world: Any, belief: dict[str, float], reason: str
    ) -> None:
        """The robot's turn when it cannot read the structure: it abstains, saying why."""
        turn.steps.append(
            StepRecord(
                step=len(turn.steps),
                actor="robot",
                action=None,
                state_before=_cells(turn.state),
                state_after=_cells(turn.state),
                decision="abstain",
                belief=dict(belief),
                reason=f"abstain: {reason}",
                sim_time=float(world.time),
            )
        )
        turn.actions.append("robot: abstains")
        self._event(f"robot abstains: {reason}", "WARN")

    def _after_placement(
        self,
        turn: _Turn,
        actor: str,
        label: str | None,
        before: tuple[Cell, ...],
        block: str | None,
        cell: Cell | None,
        error_mm: float | None,
        wall: float,
        world: Any,
        belief: dict[str, float],
        decision: Any = None,
    ) -> None:
        record = StepRecord(
            step=len(turn.steps),
            actor=actor,
            action=label,
            state_before=_cells(before),
            state_after=_cells(turn.state),
            decision="abstain" if label is None else "place",
            r1_posterior=_probabilities(decision.r1_posterior) if decision else None,
            r3_posterior=_probabilities(decision.r3_posterior) if decision else None,
            belief=dict(belief),
            off_model=bool(decision.off_model) if decision else False,
            reason=decision.reason if decision else "",
            block=block,
            cell=list(cell) if cell is not None else None,
            placement_error_mm=error_mm,
            sim_time=float(world.time),
            wall_s=time.perf_counter() - wall,
        )
        turn.steps.append(record)
        turn.actions.append(f"{actor}: {label or 'abstains'}")
        if self._recorder is not None:
            self._recorder.log_symbolic(turn.state, f"after {actor} {label or 'abstains'}")
        self._overlay(belief, f"after {actor}: {label or 'abstains'}", turn.actions)
        if self._video is not None:
            self._video.hold(0.8)
        if self.progress is not None:
            self.progress(len(turn.state), self._size, f"{actor}: {label or 'abstains'}")


class _Physical:
    """Turns a chosen quotient action into a physical placement and checks it by perception."""

    def __init__(self, episode: Episode, world: Any, turn: _Turn) -> None:
        from sim.perception import LatticeFrame

        s = episode.scenario
        anchor = s.anchor_pose()
        self._episode = episode
        self._world = world
        self._turn = turn
        self._anchor_xy = np.array([anchor.x, anchor.y])
        self._first = LatticeFrame.on_table(anchor.x, anchor.y, math.radians(anchor.yaw_deg),
                                            s.edge)
        self.frame: Any = None
        self.structure: frozenset[Cell] = frozenset()

    def place(
        self,
        actor: str,
        block: str,
        action: Any,
        put: Callable[[str, np.ndarray, float], Any],
    ) -> tuple[Cell, float]:
        """Place `block` for `action`, perceive, and check the state; returns (cell, error mm)."""
        from ppbr.blocks import action_for_successor, canonical

        turn = self._turn
        frame = self.frame or self._first
        cell = (0, 0, 0) if not self.structure else choose_cell(
            frame, self.structure, action.successor
        )
        pos, yaw = frame.cell_to_world(cell)
        self._episode._event(f"{actor} places {block} for {action.label!r} at cell {cell}")
        put(block, pos, yaw)
        seen = self._episode._perceive(self._world, self.frame, self._anchor_xy, turn)
        perceived = canonical(seen.cells.values())
        if turn.state and action_for_successor(turn.state, perceived) is None:
            raise UnexplainedChange(
                f"perceived {list(perceived)} is not one placement from {list(turn.state)}"
            )
        if perceived != canonical(action.successor):
            raise UnexplainedChange(
                f"{actor} meant {action.label!r} -> {list(action.successor)}, perception reads "
                f"{list(perceived)}"
            )
        self.frame = seen.frame
        self.structure = seen.structure
        turn.state = perceived
        return cell, float(np.linalg.norm(self._world.block_pose(block)[0] - pos) * 1000.0)


def run_episode(
    scenario: Scenario,
    *,
    rrd_path: str | Path | None = None,
    video_path: str | Path | None = None,
    progress: ProgressFn | None = None,
    policy_seed: int | tuple[int, ...] | None = None,
) -> EpisodeResult:
    """Run one scenario in physics and return its result (never raises for faults).

    The policies draw from `numpy.random.default_rng(policy_seed)` (default: the scenario's
    seed), as `scenarios.symbolic.run_episode(seed=...)` does, so the two can be compared.
    """
    return Episode(
        scenario, rrd_path=rrd_path, video_path=video_path, progress=progress,
        policy_seed=policy_seed,
    ).run()
