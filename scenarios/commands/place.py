"""`ppbr-sim place`: randomized pick-and-place trials, each checked through the perception shim.

A trial puts an anchor at a random pose in the workspace; the robot then places an `up` block
(on a random column) and a `side` block (against a random face), and the human's hand places
one more, in random order. After every placement the perception shim must report no fault and
the canonical state of the cells placed so far.

With `--gripper suction` the arm carries the vacuum cup and a trial builds a whole structure:
one of the gravity-buildable 4-block structures (`ppbr.blocks.enumerate_structures(4)`, drawn
uniformly, so every cell of every structure is a target, corner cells included), from a random
anchor, in a random buildable order, every block placed by the robot.

Trial k draws from its own generator, seeded with (seed, k), and resets the world from
(seed, k): `--trials 1 --start k --seed S` replays it alone. The indices of the failed trials
are printed at the end (and are "failed_trials" in --json). A robot placement that settles
more than OUTLIER_MM or OUTLIER_DEG from its target is an outlier: each is listed with its
trial (and "outliers" in --json), not only counted in the max.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scenarios.parsing import check_count, check_seed
from sim.layout import GRIPPERS

Cell = tuple[int, int, int]
FACES: tuple[Cell, ...] = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0))
MAX_HEIGHT = 3  # blocks per column
OUTLIER_MM = 2.0  # a robot placement farther than this from its target is listed
OUTLIER_DEG = 1.0  # a robot placement turned more than this from its target is listed
SUCTION_SIZE = 4  # blocks of the structures a suction trial builds


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "place",
        help="randomized robot pick-and-place trials, checked through perception",
        description="Run N randomized trials: an anchor at a random pose and yaw on the table, "
        "then robot 'up' and 'side' placements on random faces and a placement by the "
        "human's hand, each checked through the perception shim. Reports the success rate, "
        "position and yaw errors after settling, the physics real-time factor and IK times.",
    )
    parser.add_argument("--trials", type=int, default=20, help="number of trials (default 20)")
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="random seed (default 0); trial k draws from its own generator seeded with "
        "(seed, k), so any trial can be replayed alone",
    )
    parser.add_argument(
        "--start",
        type=int,
        default=0,
        metavar="N",
        help="index of the first trial (default 0); --trials 1 --start N --seed S replays "
        "trial N of seed S",
    )
    parser.add_argument(
        "--gripper",
        choices=GRIPPERS,
        default="jaws",
        help="the arm's end effector (default jaws); suction trials build whole 4-block "
        "structures, corner cells included",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_run)


@dataclass
class Tally:
    """What the trials measured, accumulated."""

    successes: int = 0
    position_errors: list[float] = field(default_factory=list)  # metres, robot placements
    yaw_errors: list[float] = field(default_factory=list)  # radians
    placement_trials: list[int] = field(default_factory=list)  # trial of each placement
    failures: list[str] = field(default_factory=list)
    sim_time: float = 0.0
    physics_wall: float = 0.0


def _run(args: argparse.Namespace) -> int:
    check_count(args.trials, "--trials", 1)
    check_count(args.start, "--start", 0)
    check_seed(args.seed, "--seed")
    outcome = run_trials(args.trials, args.seed, progress=_stderr, start=args.start,
                         gripper=args.gripper)
    if args.json:
        print(json.dumps(outcome.to_json(), indent=2))
    else:
        _print_table(outcome)
    return 0


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def trial_rng(seed: int, trial: int) -> np.random.Generator:
    """The generator of one trial: a function of (seed, trial) alone, so trial k can be
    replayed without running the trials before it."""
    return np.random.default_rng([seed, trial])


def run_trials(
    trials: int,
    seed: int,
    progress: Callable[[str], None] | None = None,
    start: int = 0,
    gripper: str = "jaws",
) -> Outcome:
    """Run trials start .. start + trials - 1 on a fresh world; each draws from its own
    generator (trial_rng) and resets the world from (seed, trial)."""
    from planner.pick_place import PickPlace
    from sim.hand import Hand
    from sim.world import World

    world = World.load(gripper=gripper)  # type: ignore[arg-type]
    tally = Tally()
    planner = PickPlace(gripper=gripper)  # type: ignore[arg-type]
    trial_fn = run_trial if gripper == "jaws" else run_suction_trial
    hand = Hand(world)
    failed: list[int] = []
    began = time.perf_counter()
    for done, trial in enumerate(range(start, start + trials), 1):
        world.reset(seed * 100_003 + trial)
        first = len(tally.position_errors)
        stepped = _physics_clock(world)
        problem = trial_fn(world, planner, hand, trial_rng(seed, trial), tally)
        steps, stepping = np.subtract(_physics_clock(world), stepped)
        tally.sim_time += steps * world.timestep
        tally.physics_wall += stepping
        tally.placement_trials += [trial] * (len(tally.position_errors) - first)
        if problem is None:
            tally.successes += 1
        else:
            failed.append(trial)
            tally.failures.append(f"trial {trial}: {problem}")
        if progress is not None:
            mine = tally.position_errors[first:]
            yaws = tally.yaw_errors[first:]
            worst = f"{max(mine) * 1e3:.2f} mm" if mine else "-"
            worst_yaw = f"{math.degrees(max(yaws)):.2f} deg" if yaws else "-"
            progress(
                f"trial {trial} ({done}/{trials}): {'ok' if problem is None else problem} "
                f"(worst robot error {worst}, {worst_yaw}; successes {tally.successes}/{done})"
            )
    wall = time.perf_counter() - began
    return Outcome(
        trials=trials,
        successes=tally.successes,
        position_errors_mm=tuple(e * 1e3 for e in tally.position_errors),
        yaw_errors_deg=tuple(math.degrees(e) for e in tally.yaw_errors),
        physics_rtf=tally.sim_time / tally.physics_wall if tally.physics_wall else 0.0,
        end_to_end_rtf=tally.sim_time / wall if wall else 0.0,
        ik_solve_ms=tuple(planner.ik_stats.solve_ms),
        failures=tuple(tally.failures),
        failed_trials=tuple(failed),
        placement_trials=tuple(tally.placement_trials),
        gripper=gripper,
    )


@dataclass(frozen=True)
class Outcome:
    """Everything the trials measured."""

    trials: int
    successes: int
    position_errors_mm: tuple[float, ...]
    yaw_errors_deg: tuple[float, ...]
    physics_rtf: float  # simulated time / wall time spent in mj_step
    end_to_end_rtf: float  # simulated time / wall time of the whole run
    ik_solve_ms: tuple[float, ...]
    failures: tuple[str, ...]
    failed_trials: tuple[int, ...] = ()  # indices of the trials that failed
    placement_trials: tuple[int, ...] = ()  # the trial of each robot placement
    gripper: str = "jaws"

    @property
    def outliers(self) -> list[dict[str, float | int]]:
        """Robot placements beyond OUTLIER_MM or OUTLIER_DEG, with their trials."""
        trials = self.placement_trials or (-1,) * len(self.position_errors_mm)
        return [
            {"trial": t, "position_error_mm": p, "yaw_error_deg": y}
            for t, p, y in zip(trials, self.position_errors_mm, self.yaw_errors_deg, strict=True)
            if p > OUTLIER_MM or y > OUTLIER_DEG
        ]

    def to_json(self) -> dict[str, Any]:
        """The report with the keys issue 4 lists, plus the indices of the failed trials and
        the outlying placements."""
        pos = _stats(self.position_errors_mm)
        yaw = _stats(self.yaw_errors_deg)
        ik = np.asarray(self.ik_solve_ms) if self.ik_solve_ms else np.array([np.nan])
        return {
            "trials": self.trials,
            "success_rate": self.successes / self.trials,
            "position_error_mm": pos,
            "yaw_error_deg": yaw,
            "real_time_factor": self.physics_rtf,
            "ik_solve_ms": {"median": float(np.median(ik)), "p99": float(np.percentile(ik, 99))},
            "failed_trials": list(self.failed_trials),
            "gripper": self.gripper,
            "robot_placements": len(self.position_errors_mm),
            "outlier_limits": {"position_error_mm": OUTLIER_MM, "yaw_error_deg": OUTLIER_DEG},
            "outliers": self.outliers,
        }


def _stats(values: tuple[float, ...]) -> dict[str, float]:
    if not values:
        return {"median": math.nan, "max": math.nan}
    return {"median": float(np.median(values)), "max": float(np.max(values))}


def _physics_clock(world: Any) -> tuple[int, float]:
    """The world's steps so far and MuJoCo's own timer of the wall time inside `mj_step`
    (which also runs inside the open-loop runs, where no Python call wraps a step)."""
    import mujoco

    return world.steps, float(world.data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration)


def run_trial(
    world: Any, planner: Any, hand: Any, rng: np.random.Generator, tally: Tally
) -> str | None:
    """One randomized trial; returns None on success or a one-line description of the failure."""
    from planner.errors import PlannerError
    from ppbr.blocks import canonical
    from sim.errors import SimError
    from sim.layout import WORKSPACE
    from sim.perception import LatticeFrame, perceive

    x = rng.uniform(*WORKSPACE.x)
    y = rng.uniform(*WORKSPACE.y)
    frame = LatticeFrame.on_table(x, y, rng.uniform(-math.pi, math.pi))
    anchor_by_robot = bool(rng.integers(2))
    steps = [("robot", "up"), ("robot", "side"), ("hand", str(rng.choice(["up", "side"])))]
    order = [steps[i] for i in rng.permutation(len(steps))]
    plan = [("robot" if anchor_by_robot else "hand", "anchor"), *order]
    cells: set[Cell] = set()
    for who, kind in plan:
        cell = (0, 0, 0) if kind == "anchor" else _pick_cell(cells, kind, who, frame, rng)
        if cell is None:
            return f"no {kind} cell for the {who} around {sorted(cells)}"
        pos, yaw = frame.cell_to_world(cell)
        try:
            if who == "robot":
                block = world.next_block("robot")
                result = planner.place_block(world, block, pos, yaw)
                tally.position_errors.append(result.position_error)
                tally.yaw_errors.append(result.yaw_error)
            else:
                hand.place(world.next_block("human"), pos, yaw)
        except (PlannerError, SimError) as exc:
            return f"{who} {kind} at {cell}: {type(exc).__name__}: {exc}"
        cells.add(cell)
        seen = perceive(world, near=np.asarray(frame.origin))
        if seen.faults:
            return f"after {who} {kind} at {cell}: perception faults {seen.faults}"
        expected = canonical(cells)
        if seen.state != expected:
            return f"after {who} {kind} at {cell}: perceived {seen.state}, expected {expected}"
    return None


def run_suction_trial(
    world: Any, planner: Any, hand: Any, rng: np.random.Generator, tally: Tally
) -> str | None:
    """One suction trial: the robot builds a random 4-block structure from a random anchor in
    a random buildable order; None on success or a one-line description of the failure."""
    from planner.errors import PlannerError
    from ppbr.blocks import canonical, enumerate_structures
    from sim.errors import SimError
    from sim.layout import WORKSPACE
    from sim.perception import LatticeFrame, perceive

    structures = enumerate_structures(SUCTION_SIZE)
    shape = structures[int(rng.integers(len(structures)))]
    order = build_order(shape, rng)
    frame = LatticeFrame.on_table(
        rng.uniform(*WORKSPACE.x), rng.uniform(*WORKSPACE.y), rng.uniform(-math.pi, math.pi)
    )
    cells: set[Cell] = set()
    for cell in order:
        pos, yaw = frame.cell_to_world(cell)
        try:
            result = planner.place_block(world, world.next_block("robot"), pos, yaw)
        except (PlannerError, SimError) as exc:
            return f"robot at {cell} of {shape}: {type(exc).__name__}: {exc}"
        tally.position_errors.append(result.position_error)
        tally.yaw_errors.append(result.yaw_error)
        cells.add(cell)
        seen = perceive(world, near=np.asarray(frame.origin))
        if seen.faults:
            return f"after robot at {cell} of {shape}: perception faults {seen.faults}"
        if seen.state != canonical(cells):
            return f"after robot at {cell}: perceived {seen.state}, expected {canonical(cells)}"
    return None


def build_order(shape: tuple[Cell, ...], rng: np.random.Generator) -> list[Cell]:
    """A random order of the cells in which every cell is supported when placed and touches
    the cells before it (the first on the table)."""
    remaining, order = set(shape), list[Cell]()
    while remaining:
        placed = set(order)
        options = sorted(
            c for c in remaining
            if (c[2] == 0 or (c[0], c[1], c[2] - 1) in placed)
            and (not placed or any(_adjacent(c, p) for p in placed))
        )
        cell = options[int(rng.integers(len(options)))]
        order.append(cell)
        remaining.remove(cell)
    return order


def _adjacent(a: Cell, b: Cell) -> bool:
    return sum(abs(i - j) for i, j in zip(a, b, strict=True)) == 1


def _pick_cell(
    cells: set[Cell], kind: str, who: str, frame: Any, rng: np.random.Generator
) -> Cell | None:
    """A random free cell of the given kind next to the structure (and, for the robot, one
    whose jaws have room: no neighbours across both horizontal axes)."""
    from sim.layout import STRUCTURE_BOUNDS

    if kind == "up":
        tops = [c for c in cells if (c[0], c[1], c[2] + 1) not in cells and c[2] + 1 < MAX_HEIGHT]
        options = [(c[0], c[1], c[2] + 1) for c in tops]
    else:
        ground = [c for c in cells if c[2] == 0]
        options = sorted({(c[0] + f[0], c[1] + f[1], 0) for c in ground for f in FACES} - cells)
        options = [c for c in options if STRUCTURE_BOUNDS.contains(frame.cell_to_world(c)[0])]
        if who == "robot":
            options = [c for c in options if _jaw_room(cells, c)]
    if not options:
        return None
    return options[int(rng.integers(len(options)))]


def _jaw_room(cells: set[Cell], cell: Cell) -> bool:
    """Whether one horizontal axis through the cell has no neighbour in the cell's layer."""
    x, y, z = cell
    along_x = (x + 1, y, z) in cells or (x - 1, y, z) in cells
    along_y = (x, y + 1, z) in cells or (x, y - 1, z) in cells
    return not (along_x and along_y)


def _print_table(outcome: Outcome) -> None:
    report = outcome.to_json()
    pos, yaw, ik = report["position_error_mm"], report["yaw_error_deg"], report["ik_solve_ms"]
    lines = [
        f"gripper             {outcome.gripper}",
        f"trials              {outcome.trials}",
        f"success rate        {report['success_rate'] * 100:.1f} %",
        f"robot placements    {len(outcome.position_errors_mm)}",
        f"position error      median {pos['median']:.2f} mm, max {pos['max']:.2f} mm",
        f"yaw error           median {yaw['median']:.2f} deg, max {yaw['max']:.2f} deg",
        f"real-time factor    {outcome.physics_rtf:.1f} (physics steps), "
        f"{outcome.end_to_end_rtf:.1f} end to end (with IK, control and perception)",
        f"IK solve time       median {ik['median']:.2f} ms, p99 {ik['p99']:.2f} ms",
    ]
    lines += [f"failed: {failure}" for failure in outcome.failures]
    failed = ", ".join(str(t) for t in outcome.failed_trials) or "none"
    lines.append(f"failed trials       {failed}")
    outliers = outcome.outliers
    lines.append(f"outliers            {len(outliers)} beyond {OUTLIER_MM} mm or {OUTLIER_DEG} deg"
                 + ("" if outliers else " (none)"))
    lines += [
        f"  trial {o['trial']}: {o['position_error_mm']:.2f} mm, {o['yaw_error_deg']:.2f} deg"
        for o in outliers
    ]
    print("\n".join(lines))
