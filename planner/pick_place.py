"""Pick a cube from anywhere on the table and set it down on a target pose, with the arm's
end effector: the parallel jaws (a friction grasp) or the vacuum cup (an adhesion actuator
holding the cube by its top face).

One placement: approach, descend, grasp, lift, transport, align, lower, release, retreat.
Before letting go the planner measures the held cube's pose (at approach height and again just
above the target) and moves the tool by the error, because the cube slips in the soft friction
grasp (or creeps on the cup) by millimetres. A failed placement is retried once from a fresh
grasp.
"""

from __future__ import annotations

import math

import numpy as np

from planner.arm import (
    GRIPPER_CLOSED,
    GRIPPER_OPEN,
    HOME_Q,
    JAW_HOLDING_MIN,
    SUCTION_OFF,
    SUCTION_ON,
    ArmIndex,
)
from planner.errors import (
    BlockFell,
    GraspLost,
    PlacementMissed,
    PlannerError,
    SuctionLost,
    UnreachableTarget,
)
from planner.grasp import (
    away_from_neighbours,
    closest,
    free_squeeze_angles,
    natural_squeeze,
)
from planner.ik import ArmIk, IkStats, Obstacle
from planner.motion import Mover
from planner.placement import (
    PlaceResult,
    PlaceSettings,
    cup_touches,
    moved_since,
    structure_poses,
    tilt_on_tool,
)
from planner.poses import tool_squeeze_angle
from planner.trajectory import JointPath, ToolPose, line
from sim.angles import QUARTER, cube_yaw, fold_quarter, toppled, upright
from sim.layout import BLOCK_EDGE
from sim.scene import GRIPPERS, Gripper
from sim.world import World

HOME_CLEARANCE: float = 0.2  # tool height before swinging home in joint space (metres)
HOME_JOINT_SPEED: float = 0.8  # average rad/s of the fastest joint on the way home
SETTLE_S: float = 2.0  # longest wait for the blocks to rest (they do in well under 1 s)
RELEASE_S: float = 0.2  # jaws opening (or the cup switching off) before the tool moves away
PREGRASP_OPEN_S: float = 0.1  # jaws opening to their released width above a cube
DWELL_S: float = 0.1  # a still moment before checking a contact, so transients have passed
GRIP_SETTLE_S: float = 0.2  # after closing: the pads' friction contacts reach steady force
BACK_OFF_M: float = 0.06  # lift after letting go, at least: clear of the cube's top (5 cm)
MIN_HOME_S: float = 0.5  # shortest swing home: a near-home arm still moves without a jolt


class PickPlace:
    """The arm's pick-and-place skill; keeps IK timings and physics time across placements."""

    def __init__(
        self,
        settings: PlaceSettings | None = None,
        stats: IkStats | None = None,
        *,
        gripper: Gripper = "jaws",
    ) -> None:
        if gripper not in GRIPPERS:
            raise ValueError(f"unknown gripper {gripper!r}; choose one of {GRIPPERS}")
        self.gripper: Gripper = gripper
        self.settings = settings or PlaceSettings()
        self.ik_stats = stats if stats is not None else IkStats()
        self.ik = ArmIk(self.ik_stats, gripper=gripper)
        self.physics_wall = 0.0
        self.physics_sim = 0.0

    # --- public ---------------------------------------------------------------------------

    def place_block(
        self, world: World, block_id: str, target_pos: np.ndarray, target_yaw: float
    ) -> PlaceResult:
        """Move `block_id` to rest at `target_pos` (its centre) with yaw `target_yaw` (mod 90).

        Raises UnreachableTarget, GraspLost (SuctionLost for the cup), BlockFell or
        PlacementMissed. The world must carry this planner's gripper (World.load(gripper=...)).
        """
        target_pos = np.asarray(target_pos, dtype=float)
        if world.gripper != self.gripper:
            raise ValueError(f"the planner drives the {self.gripper}, the world's arm carries "
                             f"the {world.gripper}")
        mover = Mover(world)
        before = structure_poses(world, exclude=block_id)
        try:
            attempt = self._place_with_retry(world, mover, block_id, target_pos, target_yaw)
            pos, quat = world.block_pose(block_id)
            result = PlaceResult(
                block_id=block_id,
                position_error=float(np.linalg.norm(pos - target_pos)),
                yaw_error=abs(fold_quarter(cube_yaw(quat) - target_yaw)),
                others_moved=moved_since(world, before),
                attempts=attempt,
            )
            if self.settings.park:
                self._home(world, mover)
            return result
        except PlannerError:
            # Leave the arm out of the way (the human's hand works there next), then report.
            if self.settings.park:
                self._recover(world, mover)
            raise
        finally:
            world.hold_by_friction(False)
            self.physics_wall += mover.physics_wall
            self.physics_sim += mover.physics_sim

    def _place_with_retry(
        self, world: World, mover: Mover, block_id: str, target_pos: np.ndarray, target_yaw: float
    ) -> int:
        """Run one attempt, and a second from a fresh grasp; returns the attempts used."""
        try:
            self._attempt(world, mover, block_id, target_pos, target_yaw)
            return 1
        except (GraspLost, PlacementMissed):
            self._let_go(world, mover)
            world.settle(max_time=SETTLE_S)
            _, quat = world.block_pose(block_id)
            if toppled(quat):
                raise BlockFell(f"{block_id} toppled; cannot grasp it again") from None
        self._attempt(world, mover, block_id, target_pos, target_yaw)
        return 2

    def _recover(self, world: World, mover: Mover) -> None:
        """Best effort after a failure: open the jaws, back off and go home."""
        try:
            self._let_go(world, mover)
            self._home(world, mover)
        except PlannerError:
            mover.jaws(mover.index.released, RELEASE_S)  # the caller gets the first error, not this

    # --- one attempt ----------------------------------------------------------------------

    def _attempt(
        self, world: World, mover: Mover, block_id: str, target_pos: np.ndarray, target_yaw: float
    ) -> None:
        """One try: pick the cube where it lies, put it down on the target, let go, check."""
        others = [world.block_pose(b)[0] for b in world.block_ids() if b != block_id]
        self.ik.set_obstacles(
            [Obstacle(*world.block_pose(b), BLOCK_EDGE / 2) for b in world.block_ids()
             if b != block_id]
        )
        place_angles = self._tool_angles(target_pos, target_yaw, others)
        if not place_angles:
            raise UnreachableTarget(
                f"target {np.round(target_pos, 3).tolist()} has neighbours across both axes: "
                "no room for the jaws"
            )
        travel_z = self._travel_height(world, block_id, target_pos)
        tool, offset = self._pick(world, mover, block_id, others, travel_z)
        grip_yaw = fold_quarter(cube_yaw(world.block_pose(block_id)[1]) - tool.squeeze)
        place_squeeze = closest(place_angles, natural_squeeze(target_pos)) - grip_yaw
        self._deliver(world, mover, tool, block_id, offset, target_pos, target_yaw,
                      place_squeeze, away_from_neighbours(target_pos, others, BLOCK_EDGE))
        # Release and retreat.
        if mover.index.suction:
            mover.jaws(SUCTION_OFF, self.settings.suction_time)
        else:
            mover.jaws(mover.index.jaw(world.data) + self.settings.open_travel, RELEASE_S)
        mover.wait(DWELL_S)
        self._let_go(world, mover)
        self._verify(world, block_id, target_pos, target_yaw)

    def _pick(
        self, world: World, mover: Mover, block_id: str, others: list[np.ndarray],
        travel_z: float,
    ) -> tuple[ToolPose, np.ndarray]:
        """Approach, descend, grasp and lift; returns the tool pose and the cube's offset."""
        s = self.settings
        idx = mover.index
        cube_pos, cube_quat = world.block_pose(block_id)
        if toppled(cube_quat):
            tilt = upright(cube_quat)[0]
            raise BlockFell(f"{block_id} is not upright ({tilt:.0f} deg)")
        pick_angles = self._tool_angles(cube_pos, cube_yaw(cube_quat), others)
        if not pick_angles:
            raise UnreachableTarget(f"{block_id} has neighbours across both axes: no room to grip")
        squeeze = closest(pick_angles, natural_squeeze(cube_pos))
        tool = self._commanded_tool(mover)
        mover.jaws(idx.released, PREGRASP_OPEN_S)
        above_cube = ToolPose(cube_pos + [0, 0, s.pregrasp_height], squeeze)
        tool = self._move(mover, tool, tool.at_height(max(tool.pos[2], travel_z)))
        tool = self._move(mover, tool, above_cube.at_height(max(travel_z, above_cube.pos[2])))
        tool = self._move(mover, tool, above_cube)
        grasp = cube_pos + [0, 0, s.cup_standoff if idx.suction else 0.0]
        tool = self._move(mover, tool, ToolPose(grasp, squeeze), s.fine_speed)
        mover.converge()
        world.hold_by_friction(True)  # until _let_go has opened the grip
        if idx.suction:
            mover.jaws(SUCTION_ON, s.suction_time)
            mover.wait(DWELL_S)
            if not cup_touches(world, idx, block_id):
                raise SuctionLost(f"the cup does not touch {block_id}")
        else:
            mover.jaws(GRIPPER_CLOSED, s.close_time)
            mover.wait(GRIP_SETTLE_S)
            if idx.jaw(world.data) < JAW_HOLDING_MIN:
                raise GraspLost(f"jaws closed on nothing at {block_id}")
        tool = self._move(mover, tool, tool.at_height(travel_z), s.fine_speed * 2)
        mover.converge()
        offset = self._held_offset(world, idx, block_id)
        if np.linalg.norm(offset) > s.slip_limit:
            error = SuctionLost if idx.suction else GraspLost
            raise error(f"{block_id} slipped {np.linalg.norm(offset) * 1e3:.0f} mm in the lift")
        self._check_held(world, idx, block_id)
        return tool, offset

    def _deliver(
        self, world: World, mover: Mover, tool: ToolPose, block_id: str, offset: np.ndarray,
        target_pos: np.ndarray, target_yaw: float, squeeze: float, away: np.ndarray,
    ) -> None:
        """Transport, align, lower and align again, ending with the cube on its target.

        A cube lowered flush against a neighbour catches on it and turns in the grasp, so it
        comes down `side_gap` away from its same-layer neighbours (direction `away`) and
        slides in at the bottom. It is aligned from its measured pose above the structure and
        again just above its support.
        """
        s = self.settings
        standoff = s.side_gap * away
        high = target_pos + standoff
        high[2] = tool.pos[2] + offset[2]
        tool = self._move(mover, tool, ToolPose(high - offset, squeeze))
        self._check_held(world, mover.index, block_id)
        tool = self._correct(world, mover, tool, block_id, high, target_yaw, 1)
        if mover.index.suction:
            self._deliver_on_cup(world, mover, tool, block_id, target_pos, target_yaw, standoff,
                                 high)
            return
        # Corrected hovering just above the support, then set down straight: corrected on
        # the support, a cube pressed onto it sticks while the tool moves by the measured
        # error, the pads take up the difference, and the cube springs off when the jaws
        # open (measured: tool 1.3 mm off its command before the release, cube 2.6 mm off
        # after it; 4.0 mm error on an up placement, place trial 102, seed 7).
        hover = target_pos + standoff + [0, 0, max(s.hover_gap, s.release_gap)]
        tool = self._move(mover, tool, tool.moved(hover - high), s.fine_speed)
        tool = self._correct(world, mover, tool, block_id, hover, target_yaw, s.corrections)
        low = target_pos + standoff + [0, 0, s.release_gap]
        if np.any(low != hover):
            tool = self._move(mover, tool, tool.moved(low - hover), s.fine_speed)
            mover.converge()
        if np.any(standoff):
            self._move(mover, tool, tool.moved(-standoff), s.fine_speed)
            mover.converge()
        self._check_held(world, mover.index, block_id)

    def _deliver_on_cup(
        self, world: World, mover: Mover, tool: ToolPose, block_id: str,
        target_pos: np.ndarray, target_yaw: float, standoff: np.ndarray, high: np.ndarray,
    ) -> None:
        """The cup's way down: to `hover_gap` above the support beside the cell (`standoff`
        from its same-layer neighbours), corrected, in sideways at that height, corrected
        again, then straight down onto the support. The cup holds the cube by its top, so
        nothing beside the cube is in the way, and it never slides on its support."""
        s = self.settings
        hover = target_pos + standoff + [0, 0, s.hover_gap]
        tool = self._move(mover, tool, tool.moved(hover - high), s.fine_speed)
        tool = self._correct(world, mover, tool, block_id, hover, target_yaw, 1)
        above = target_pos + [0, 0, s.hover_gap]
        if np.any(standoff):
            tool = self._move(mover, tool, tool.moved(above - hover), s.fine_speed)
        tool = self._correct(world, mover, tool, block_id, above, target_yaw, s.corrections)
        low = target_pos + [0, 0, s.release_gap]
        self._move(mover, tool, tool.moved(low - above), s.fine_speed)
        mover.converge()
        self._check_held(world, mover.index, block_id)

    def _tool_angles(
        self, center: np.ndarray, yaw: float, others: list[np.ndarray]
    ) -> list[float]:
        """Tool angles (the jaws' squeeze direction) that may take or set down a cube here:
        for the jaws, the free squeeze axes; the cup holds a cube by its top, from any of its
        four sides."""
        if self.gripper == "suction":
            return [yaw + k * QUARTER for k in range(4)]
        return free_squeeze_angles(center, yaw, others, BLOCK_EDGE)

    # --- steps ----------------------------------------------------------------------------

    def _move(self, mover: Mover, start: ToolPose, goal: ToolPose, speed: float | None = None
              ) -> ToolPose:
        path = line(self.ik, start, goal, mover.q_target, speed or self.settings.move_speed)
        mover.follow(path)
        return goal

    def _correct(
        self, world: World, mover: Mover, tool: ToolPose, block_id: str,
        goal: np.ndarray, goal_yaw: float, iterations: int,
    ) -> ToolPose:
        """Move the tool by the held cube's measured pose error, up to `iterations` times."""
        for _ in range(iterations):
            mover.converge()
            pos, quat = world.block_pose(block_id)
            error = pos - goal
            if np.linalg.norm(error) > self.settings.slip_limit:
                raise GraspLost(f"{block_id} is {np.linalg.norm(error) * 1e3:.0f} mm off course")
            yaw_err = fold_quarter(cube_yaw(quat) - goal_yaw)
            if np.linalg.norm(error) < self.settings.correction_tolerance and abs(yaw_err) < 2e-3:
                break
            tool = self._move(
                mover, tool, ToolPose(tool.pos - error, tool.squeeze - yaw_err),
                self.settings.fine_speed,
            )
        mover.converge()
        return tool

    def _let_go(self, world: World, mover: Mover) -> None:
        """Open the jaws fully (or switch the suction off) and back the tool straight up, clear
        of the blocks."""
        if mover.index.suction:
            mover.jaws(SUCTION_OFF, self.settings.suction_time)
        else:
            mover.jaws(GRIPPER_OPEN, RELEASE_S)
        world.hold_by_friction(False)
        tool = self._tool_now(world, mover.index)
        up = max(tool.pos[2] + BACK_OFF_M, self._travel_height(world, None, tool.pos))
        lift_speed = 2 * self.settings.fine_speed
        self._move(mover, self._commanded_tool(mover), tool.at_height(up), lift_speed)

    def _home(self, world: World, mover: Mover) -> None:
        """Up to clear every block, then straight to HOME_Q in joint space.

        Not a tool line: at the far edge of the table, rising to the ready pose's height
        (0.5 m) runs into the arm's reach and stalls the IK; in joint space there is no IK.
        """
        tool = self._commanded_tool(mover)
        clear = max(tool.pos[2], self._travel_height(world, None, tool.pos), HOME_CLEARANCE)
        self._move(mover, tool, tool.at_height(clear))
        start = mover.q_target
        duration = max(MIN_HOME_S, float(np.max(np.abs(HOME_Q - start))) / HOME_JOINT_SPEED)
        mover.follow(JointPath(np.array([start, HOME_Q]), duration))
        mover.converge()

    def _verify(self, world: World, block_id: str, target_pos: np.ndarray, target_yaw: float
                ) -> None:
        world.settle(max_time=SETTLE_S)
        pos, quat = world.block_pose(block_id)
        if toppled(quat):
            raise BlockFell(f"{block_id} toppled ({upright(quat)[0]:.0f} deg tilt)")
        error = float(np.linalg.norm(pos - target_pos))
        yaw_err = abs(fold_quarter(cube_yaw(quat) - target_yaw))
        if error > self.settings.miss_limit or yaw_err > self.settings.miss_yaw:
            raise PlacementMissed(
                f"{block_id} settled {error * 1e3:.1f} mm / {math.degrees(yaw_err):.1f} deg "
                "from its target"
            )

    # --- measurements ---------------------------------------------------------------------

    def _tool_now(self, world: World, idx: ArmIndex) -> ToolPose:
        pos, rot = idx.tcp_pose(world.data)
        return ToolPose(pos, tool_squeeze_angle(rot))

    def _commanded_tool(self, mover: Mover) -> ToolPose:
        pos, rot = self.ik.forward(mover.q_target)
        return ToolPose(pos, tool_squeeze_angle(rot))

    def _held_offset(self, world: World, idx: ArmIndex, block_id: str) -> np.ndarray:
        """Cube centre minus tool position (world frame)."""
        return world.block_pose(block_id)[0] - idx.tcp_pose(world.data)[0]

    def _check_held(self, world: World, idx: ArmIndex, block_id: str) -> None:
        now = self._held_offset(world, idx, block_id)
        if idx.suction:
            _, tool_rot = idx.tcp_pose(world.data)
            tilt = tilt_on_tool(world, tool_rot, block_id)
            if (not cup_touches(world, idx, block_id)
                    or np.linalg.norm(now) > self.settings.slip_limit
                    or tilt > self.settings.suction_tilt):
                raise SuctionLost(
                    f"{block_id} is {np.linalg.norm(now) * 1e3:.0f} mm from the tool and "
                    f"tilted {math.degrees(tilt):.1f} deg on the cup"
                )
            return
        if idx.jaw(world.data) < JAW_HOLDING_MIN or np.linalg.norm(now) > self.settings.slip_limit:
            raise GraspLost(
                f"{block_id} is {np.linalg.norm(now) * 1e3:.0f} mm from the tool "
                f"(jaws at {idx.jaw(world.data) * 1e3:.0f} mm)"
            )

    def _travel_height(self, world: World, block_id: str | None, target: np.ndarray) -> float:
        """Tool height at which a held cube clears every block on the table."""
        s = self.settings
        tops = [world.block_pose(b)[0][2] + BLOCK_EDGE / 2 for b in world.block_ids()
                if b != block_id]
        top = max(tops + [target[2] + BLOCK_EDGE / 2, 0.0])
        return top + s.travel_clearance + BLOCK_EDGE / 2
