"""The physical world: the human's hand and the robot's arm place cubes in MuJoCo, and the
perception shim (SPEC §3) reads the structure back.

A quotient action becomes a target cell in the anchor's lattice frame
(`ppbr.blocks.realizing_cells`), chosen nearest the workspace centre among the cells the actor
can place.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ppbr.blocks import Action, Canonical, Cell, realizing_cells
from scenarios.errors import NotOnePlacement
from scenarios.worlds.base import Perceived, PlacementPlan, SamplesFn, TickFn, WorldInfo

if TYPE_CHECKING:  # the annotations only: mujoco loads when an episode begins
    from planner.pick_place import PickPlace
    from sim.hand import Hand
    from sim.layout import Gripper
    from sim.motor_noise import MotorNoise
    from sim.perception import LatticeFrame, Perception
    from sim.world import Owner, World

SETTLE_BEFORE_PERCEIVING_S = 2.0
"""Longest wait for the blocks to rest before perception reads them (placements settle in
well under a second; a block still moving after this is reported as `moving`)."""
MOTOR_NOISE_STREAM = 0x4D4E
"""Second word of the hand's noise generator's seed, [world seed, this]: its own stream."""
TIE_ROUNDING_M = 1e-3
"""Cell distances to the workspace centre are compared rounded to 1 mm, so that perception
noise in the lattice frame never breaks a tie between symmetric cells."""


def choose_cell(
    frame: LatticeFrame,
    structure: frozenset[Cell],
    successor: Canonical,
    refuse: Callable[[Cell], str | None] | None = None,
) -> Cell:
    """The cell that realises a quotient action: one `refuse` has no reason against (the
    actor can place it), inside the structure bounds, nearest the workspace centre (ties by
    the cell itself). Raises `UnreachableTarget` when every realizing cell is refused."""
    from planner.errors import UnreachableTarget
    from sim.layout import STRUCTURE_BOUNDS, WORKSPACE

    cells = realizing_cells(structure, successor)
    if not cells:
        raise NotOnePlacement(f"{list(successor)} is not one placement from {sorted(structure)}")
    if refuse is not None:
        reasons = {c: refuse(c) for c in cells}
        cells = [c for c in cells if reasons[c] is None]
        if not cells:
            raise UnreachableTarget("; ".join(str(r) for r in reasons.values()))
    centre = np.array([np.mean(WORKSPACE.x), np.mean(WORKSPACE.y)])
    inside = [c for c in cells if STRUCTURE_BOUNDS.contains(frame.cell_to_world(c)[0])]
    digits = round(-math.log10(TIE_ROUNDING_M))

    def distance(cell: Cell) -> tuple[float, Cell]:
        xy = frame.cell_to_world(cell)[0][:2]
        return round(float(np.linalg.norm(xy - centre)), digits), cell

    return min(inside or cells, key=distance)


def mujoco_warnings(physics: World) -> dict[str, int]:
    """Non-zero MuJoCo warning counters of a world's data, by warning name."""
    import mujoco

    counts = {
        name.removeprefix("mjWARN_").lower(): int(physics.data.warning[int(value)].number)
        for name, value in mujoco.mjtWarning.__members__.items()
        if name != "mjNWARNING"
    }
    return {k: v for k, v in counts.items() if v}


@dataclass(frozen=True)
class _Scene:
    """The physics of one episode: the world, the human's hand, the arm's planner."""

    physics: World
    hand: Hand
    planner: PickPlace


class PhysicalWorld:
    """One MuJoCo scene, its hand, the arm's planner and perception, for one episode."""

    kind = "physical"

    def __init__(
        self,
        seed: int,
        anchor_xy: tuple[float, float],
        anchor_yaw: float,
        gripper: Gripper = "jaws",
        human_motor: MotorNoise | None = None,
    ) -> None:
        self.seed = seed
        self.gripper: Gripper = gripper
        self.human_motor = human_motor
        self.anchor_xy = (float(anchor_xy[0]), float(anchor_xy[1]))
        self.anchor_yaw = float(anchor_yaw)
        self.frame: LatticeFrame | None = None
        self.structure: frozenset[Cell] = frozenset()
        self._scene: _Scene | None = None
        self._seen: Perception | None = None

    @property
    def physics(self) -> World | None:
        """The MuJoCo world of the episode in progress (None before it begins)."""
        return None if self._scene is None else self._scene.physics

    @property
    def scene(self) -> _Scene:
        if self._scene is None:
            raise RuntimeError("the physical world has not begun an episode")
        return self._scene

    def begin(self, start: Canonical, on_tick: TickFn | None, tick_hz: float | None,
              on_samples: SamplesFn | None = None) -> WorldInfo:
        from planner.pick_place import PickPlace
        from sim.hand import Hand
        from sim.world import World

        if start:
            raise ValueError("the physical world starts from the empty table")
        physics = World.load(gripper=self.gripper)
        physics.reset(self.seed)
        if on_tick is not None and tick_hz:
            every = max(1, round(1.0 / (tick_hz * physics.timestep)))
            physics.add_listener(on_tick, every, on_samples)
        # The hand's noise draws from its own stream of the world's seed: the players' draws,
        # and so the symbolic twin, stay the same whatever the noise.
        noise_rng = np.random.default_rng([self.seed, MOTOR_NOISE_STREAM])
        hand = Hand(physics, noise=self.human_motor, rng=noise_rng)
        self._scene = _Scene(physics, hand, PickPlace(gripper=self.gripper))
        anchor = (*self.anchor_xy, self.anchor_yaw)
        return WorldInfo(self.kind, physics=physics, seed=self.seed, anchor=anchor)

    def _first_frame(self) -> LatticeFrame:
        from sim.layout import BLOCK_EDGE
        from sim.perception import LatticeFrame

        return LatticeFrame.on_table(*self.anchor_xy, self.anchor_yaw, BLOCK_EDGE)

    def plan(self, actor: str, action: Action, state: Canonical) -> PlacementPlan:
        owner = _owner(actor)
        if self.frame is None or not self.structure:
            cell: Cell = (0, 0, 0)
        else:
            refuse = self._refuse if actor == "robot" else None
            cell = choose_cell(self.frame, self.structure, action.successor, refuse)
        return PlacementPlan(actor, action, self.scene.physics.next_block(owner), cell)

    def _refuse(self, cell: Cell) -> str | None:
        """Why the robot's gripper cannot place a cell of the perceived structure, if it can't."""
        from planner.reach import placeable

        why = placeable(self.gripper, self.structure, cell)
        return None if why is None else f"{self.gripper}: {why}"

    def execute(self, plan: PlacementPlan) -> float | None:
        assert plan.block is not None and plan.cell is not None
        scene = self.scene
        frame = self.frame or self._first_frame()
        pos, yaw = frame.cell_to_world(plan.cell)
        if plan.actor == "robot" and self._seen is not None and self._seen.frame is not None:
            from sim.targets import robot_target

            # Beside the blocks as perceived, not as the ideal lattice has them.
            target = robot_target(self._seen, plan.cell)
            pos, yaw = target.pos, target.yaw
        try:
            if plan.actor == "human":
                scene.hand.place(plan.block, pos, yaw)
            else:
                scene.planner.place_block(scene.physics, plan.block, pos, yaw)
        except BaseException:  # the samples up to a fault too, but the fault is what is raised
            with contextlib.suppress(Exception):
                scene.physics.hand_over()
            raise
        scene.physics.hand_over()  # the observers' samples before the loop's next event
        return float(np.linalg.norm(scene.physics.block_pose(plan.block)[0] - pos) * 1000.0)

    def perceive(self) -> Perceived:
        from sim.perception import perceive

        physics = self.scene.physics
        physics.settle(SETTLE_BEFORE_PERCEIVING_S)  # step by step: nothing is held after it
        if self.frame is None:
            seen = perceive(physics, None, near=np.array(self.anchor_xy))
        else:
            seen = perceive(physics, self.frame)
        if seen.faults:
            return Perceived(None, tuple(sorted(seen.faults.items())))
        self.frame = seen.frame
        self.structure = seen.structure
        self._seen = seen
        return Perceived(seen.state)

    def sim_time(self) -> float | None:
        return None if self._scene is None else self._scene.physics.time

    def end(self) -> WorldInfo:
        x, y = self.anchor_xy
        warnings = mujoco_warnings(self._scene.physics) if self._scene else {}
        return WorldInfo(
            self.kind,
            extra={
                "seed": self.seed,
                "anchor": {"x": x, "y": y, "yaw_deg": math.degrees(self.anchor_yaw)},
                "robot_placer": "planner",
                "gripper": self.gripper,
                "mujoco_warnings": warnings,
            },
        )


def _owner(actor: str) -> Owner:
    if actor == "human":
        return "human"
    if actor == "robot":
        return "robot"
    raise ValueError(f"unknown actor {actor!r}")
