"""The simulated human's hand: a kinematic (mocap) hand that carries its cubes by a weld.

It takes a cube from the human's supply, lifts it, carries it above the target, lowers it
until the cube hangs just above its resting pose, corrects for the weld's sag, lets go, and
lets the cube settle under physics. The hand itself never touches anything.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ppbr.blocks import Cell
from sim.angles import fold_quarter, upright, yaw_quat
from sim.errors import HandError, PlacementFailed
from sim.layout import TABLE_BOUNDS, TABLE_Z
from sim.motor_noise import NO_ERROR, MotorNoise, ReleaseError
from sim.perception import LatticeFrame
from sim.profile import min_jerk
from sim.world import SettleResult, World

HAND_BODY = "hand"
GRIP_PREFIX = "hand_grip_"


@dataclass(frozen=True)
class HandConfig:
    """How the hand moves; the defaults were tuned on the scene (see tests/test_hand.py)."""

    speed: float = 0.5
    """Average speed along a straight segment (m/s)."""
    yaw_rate: float = 3.0
    """Average turning rate (rad/s)."""
    clearance: float = 0.04
    """Height of a carried cube's bottom above the highest block it passes (m)."""
    grip_height: float = 0.03
    """Height of the hand above the top face of the cube it holds (m)."""
    release_gap: float = 0.001
    """Height of the cube's bottom above its resting place when the hand lets go (m)."""
    side_clearance: float = 5e-5
    """Least gap kept to a neighbour beside the target when it intrudes into the cell (m)."""
    dwell: float = 0.12
    """Time the hand holds still before taking or letting go (s), for the weld to converge."""
    corrections: int = 2
    """Pre-release corrections of the hand from the held cube's measured pose."""
    settle_time: float = 2.0
    """Longest wait for the blocks to come to rest after letting go (s)."""
    max_error: float = 0.01
    """A placement further than this from its target (m) raises `PlacementFailed`."""
    park: tuple[float, float, float] = (0.5, 0.45, 0.25)
    """Where the hand waits between moves (above the human's supply)."""


@dataclass(frozen=True)
class Placement:
    """Where a cube came to rest after the hand let go of it."""

    block_id: str
    target_pos: np.ndarray
    target_yaw: float
    pos: np.ndarray
    yaw: float
    position_error: float
    """Distance between the resting centre and the target (m)."""
    yaw_error_deg: float
    """Yaw difference modulo 90° (degrees, absolute)."""
    settled: bool
    aimed_pos: np.ndarray | None = None
    """Where the hand's motor noise sent the release, moved clear of intruding neighbours
    (without noise: the target, so moved)."""
    aimed_yaw: float | None = None
    sloppy: bool = False
    """Whether the release was a sloppy drop (see `MotorNoise`)."""


class Hand:
    """The human's hand in one world: place its cubes at poses or at lattice cells."""

    def __init__(
        self,
        world: World,
        config: HandConfig | None = None,
        *,
        noise: MotorNoise | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.world = world
        self.config = config or HandConfig()
        self.noise = noise or MotorNoise()
        if not self.noise.is_zero and rng is None:
            raise HandError("a noisy hand needs a seeded generator (rng=...)")
        self.rng = rng
        model = world.model
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, HAND_BODY)
        if body < 0 or model.body_mocapid[body] < 0:
            raise HandError(f"scene has no mocap body {HAND_BODY!r}")
        self._mocap = int(model.body_mocapid[body])
        self._welds: dict[str, int] = {}
        for block_id in world.block_ids("human"):
            name = GRIP_PREFIX + block_id.removeprefix("cube_")
            eq = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, name)
            if eq < 0:
                raise HandError(f"scene has no weld {name!r} for {block_id}")
            self._welds[block_id] = eq

    # --- queries --------------------------------------------------------------------------

    @property
    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The hand's mocap position and quaternion (w, x, y, z)."""
        data = self.world.data
        return data.mocap_pos[self._mocap].copy(), data.mocap_quat[self._mocap].copy()

    def held(self) -> str | None:
        """The cube the hand holds now, if any."""
        active = [b for b, eq in self._welds.items() if self.world.data.eq_active[eq]]
        return active[0] if active else None

    def next_block(self) -> str:
        """The first human cube still on the human's supply area."""
        return self.world.next_block("human")

    # --- actions --------------------------------------------------------------------------

    def place_cell(self, frame: LatticeFrame, cell: Cell, block_id: str | None = None) -> Placement:
        """Place a cube (default: the next one from the supply) at a cell of a lattice."""
        pos, yaw = frame.cell_to_world(cell)
        return self.place(block_id or self.next_block(), pos, yaw)

    def place(self, block_id: str, target_pos: np.ndarray, target_yaw: float) -> Placement:
        """Carry a human cube to rest with its centre at `target_pos`, turned by `target_yaw`.

        The hand lets go with the cube `config.release_gap` above its target and waits for
        the blocks to settle. A neighbour that sits a little into the target's footprint (a
        placement is never exact) moves the release point away from it by that much, so the
        cube does not push it. Raises `HandError` for a block that is not the human's or when
        the hand holds another one, and `PlacementFailed` when the cube comes to rest more
        than `config.max_error` from where it was aimed.

        With motor noise (`Hand(..., noise=MotorNoise(...), rng=...)`) the release is aimed at
        the target moved by one drawn `ReleaseError` (and dropped from higher when sloppy);
        the errors reported are from the intended target, and a noisy placement never raises
        `PlacementFailed`: perception judges it.
        """
        target_pos = np.asarray(target_pos, dtype=float)
        miss = self._draw()
        aimed, aimed_yaw = target_pos + miss.offset, target_yaw + miss.yaw
        # Aimed into a neighbour, the hand sets the cube down beside it instead (it does not
        # shove blocks): that cleared point is where the placement is judged.
        aimed = self._clear_of_neighbours(block_id, aimed, aimed_yaw)
        release = aimed.copy()
        release[2] += self.config.release_gap + miss.drop
        self.carry(block_id, release, aimed_yaw)
        settled = self.release().settled
        return self._result(block_id, target_pos, target_yaw, settled, aimed, aimed_yaw, miss)

    def _draw(self) -> ReleaseError:
        """This placement's motor error (none, without drawing, for zero noise)."""
        if self.noise.is_zero or self.rng is None:
            return NO_ERROR
        return self.noise.draw(self.rng)

    def carry(self, block_id: str, cube_pos: np.ndarray, cube_yaw: float) -> None:
        """Take a human cube (unless held already) and hold it still at a pose, in the air.

        The cube turns the short way: its yaw only matters modulo 90°. Before returning, the
        hand corrects its own pose from the cube's measured one (the weld is soft and sags).
        """
        world, cfg = self.world, self.config
        if block_id not in self._welds:
            raise HandError(f"{block_id!r} is not one of the human's cubes {tuple(self._welds)}")
        held = self.held()
        if held is not None and held != block_id:
            raise HandError(f"the hand already holds {held}")
        cube_pos = np.asarray(cube_pos, dtype=float)
        edge = world.block_edge(block_id)
        if not TABLE_BOUNDS.contains(cube_pos) or cube_pos[2] < TABLE_Z + edge / 2.0 - 1e-3:
            raise HandError(f"{cube_pos} is not above the table (x, y in {TABLE_BOUNDS})")
        start, start_quat = world.block_pose(block_id)
        _, start_yaw = upright(start_quat)
        yaw = start_yaw + fold_quarter(cube_yaw - start_yaw)
        travel_z = self._travel_height(block_id, cube_pos, edge)
        above = np.array([0.0, 0.0, edge / 2.0 + cfg.grip_height])

        if held is None:
            grasp = start + above
            self._move_to(np.array([grasp[0], grasp[1], travel_z]) + above)
            self._move_to(grasp, start_yaw)
            self._hold_still(cfg.dwell)
            self._grip(block_id)
        self._carry_to(block_id, np.array([start[0], start[1], travel_z]), start_yaw)
        self._carry_to(block_id, np.array([cube_pos[0], cube_pos[1], travel_z]), yaw)
        self._carry_to(block_id, cube_pos, yaw)
        self._hold_still(cfg.dwell)
        for _ in range(cfg.corrections):
            self._correct(block_id, cube_pos, yaw)
            self._hold_still(cfg.dwell)

    def release(self) -> SettleResult:
        """Let go of the held cube, wait for the blocks to settle, and go back to the park."""
        held = self.held()
        if held is None:
            raise HandError("the hand holds no cube")
        self.world.data.eq_active[self._welds[held]] = 0
        result = self.world.settle(self.config.settle_time)
        self._move_to(self.pose[0] + np.array([0.0, 0.0, 0.05]))
        self._move_to(np.asarray(self.config.park, dtype=float), 0.0)
        return result

    # --- internals ------------------------------------------------------------------------

    def _travel_height(self, block_id: str, target: np.ndarray, edge: float) -> float:
        """z of a carried cube's centre that clears every other block and the target."""
        tops = [
            self.world.block_pose(b)[0][2] + edge for b in self.world.block_ids() if b != block_id
        ]
        highest = max([*tops, target[2] + edge / 2.0, self.world.block_pose(block_id)[0][2]])
        return highest + self.config.clearance + edge / 2.0

    def _clear_of_neighbours(self, block_id: str, target: np.ndarray, yaw: float) -> np.ndarray:
        """The target moved away from same-layer neighbours that intrude into its footprint.

        Along each of the target's horizontal axes, a neighbour beside the target must be at
        least the two cubes' half extents (the neighbour's support along that axis, which
        grows when it is turned) plus `config.side_clearance` away.
        """
        world, cfg = self.world, self.config
        half = world.block_edge(block_id) / 2.0
        axes = np.array([[np.cos(yaw), np.sin(yaw), 0.0], [-np.sin(yaw), np.cos(yaw), 0.0]])
        push = np.zeros((2, 2))  # per axis: shift towards + and towards -
        for other in world.block_ids():
            if other == block_id or world.on_supply(other):
                continue
            pos, quat = world.block_pose(other)
            delta = pos - target
            if abs(delta[2]) >= 2.0 * half:
                continue
            mat = np.empty(9)
            mujoco.mju_quat2Mat(mat, quat)
            rot = mat.reshape(3, 3)
            other_half = world.block_edge(other) / 2.0
            along = axes @ delta
            axis = int(np.argmax(np.abs(along)))
            side = 1 - axis
            support = other_half * np.abs(axes @ rot).sum(axis=1)
            if abs(along[side]) >= half + support[side]:
                continue  # beside the footprint, not in line with it
            deficit = half + support[axis] + cfg.side_clearance - abs(along[axis])
            if deficit > 0.0:
                direction = 0 if along[axis] < 0.0 else 1  # neighbour on - side: shift to +
                push[axis, direction] = max(push[axis, direction], deficit)
        shift = (push[:, 0] - push[:, 1]) @ axes
        return target + shift

    def _segment(self, goal: np.ndarray, yaw: float | None) -> tuple[np.ndarray, np.ndarray]:
        """Hand positions (n, 3) and quaternions (n, 4) along a minimum-jerk straight line."""
        cfg, dt = self.config, self.world.timestep
        pos0, quat0 = self.pose
        yaw0 = _yaw_of_z_quat(quat0)
        yaw1 = yaw0 if yaw is None else yaw
        distance = float(np.linalg.norm(goal - pos0))
        duration = max(distance / cfg.speed, abs(yaw1 - yaw0) / cfg.yaw_rate, 2.0 * dt)
        n = int(np.ceil(duration / dt))
        s = np.arange(1, n + 1) / n
        blend = np.asarray(min_jerk(s))
        positions = pos0 + blend[:, None] * (goal - pos0)
        half = (yaw0 + blend * (yaw1 - yaw0)) / 2.0
        quats = np.stack([np.cos(half), 0.0 * half, 0.0 * half, np.sin(half)], axis=1)
        return positions, quats

    def _move_to(self, goal: np.ndarray, yaw: float | None = None) -> None:
        """Move the hand along a segment, one physics step per pose."""
        positions, quats = self._segment(np.asarray(goal, dtype=float), yaw)
        self.world.move_mocap(self._mocap, positions, quats)

    def _hold_still(self, duration: float) -> None:
        self.world.step(max(1, round(duration / self.world.timestep)))

    def _grip(self, block_id: str) -> None:
        """Weld the cube to the hand in the relative pose they have now."""
        world, eq = self.world, self._welds[block_id]
        hand_pos, hand_quat = self.pose
        cube_pos, cube_quat = world.block_pose(block_id)
        inverse = np.empty(4)
        mujoco.mju_negQuat(inverse, hand_quat)
        rel_pos = np.empty(3)
        mujoco.mju_rotVecQuat(rel_pos, cube_pos - hand_pos, inverse)
        rel_quat = np.empty(4)
        mujoco.mju_mulQuat(rel_quat, inverse, cube_quat)
        # eq_data of a weld: anchor on body2 (3), relpose pos in body1 (3) and quat (4),
        # torquescale (1), and a flag that tells mj_setConst to recompute relpose (0: do not).
        world.model.eq_data[eq, 0:3] = 0.0
        world.model.eq_data[eq, 3:6] = rel_pos
        world.model.eq_data[eq, 6:10] = rel_quat
        world.model.eq_data[eq, 11] = 0.0
        world.data.eq_active[eq] = 1

    def _hand_for(
        self, block_id: str, cube_pos: np.ndarray, cube_yaw: float
    ) -> tuple[np.ndarray, float]:
        """The hand pose that puts the held cube's centre at `cube_pos` with `cube_yaw`."""
        eq = self._welds[block_id]
        rel_pos = self.world.model.eq_data[eq, 3:6]
        rel_quat = self.world.model.eq_data[eq, 6:10]
        _, rel_yaw = upright(rel_quat)
        hand_yaw = cube_yaw - rel_yaw
        offset = np.empty(3)
        mujoco.mju_rotVecQuat(offset, rel_pos, yaw_quat(hand_yaw))
        return cube_pos - offset, hand_yaw

    def _carry_to(self, block_id: str, cube_pos: np.ndarray, cube_yaw: float) -> None:
        hand_pos, hand_yaw = self._hand_for(block_id, cube_pos, cube_yaw)
        self._move_to(hand_pos, hand_yaw)

    def _correct(self, block_id: str, cube_pos: np.ndarray, cube_yaw: float) -> None:
        """Shift the hand by the held cube's measured error (the weld is soft: it sags)."""
        pos, quat = self.world.block_pose(block_id)
        _, yaw = upright(quat)
        hand_pos, hand_quat = self.pose
        hand_yaw = _yaw_of_z_quat(hand_quat)
        self._move_to(hand_pos + (cube_pos - pos), hand_yaw + fold_quarter(cube_yaw - yaw))

    def _result(
        self, block_id: str, target_pos: np.ndarray, target_yaw: float, settled: bool,
        aimed_pos: np.ndarray, aimed_yaw: float, miss: ReleaseError,
    ) -> Placement:
        pos, quat = self.world.block_pose(block_id)
        _, yaw = upright(quat)
        error = float(np.linalg.norm(pos - target_pos))
        placement = Placement(
            block_id=block_id,
            target_pos=target_pos,
            target_yaw=target_yaw,
            pos=pos,
            yaw=yaw,
            position_error=error,
            yaw_error_deg=abs(float(np.degrees(fold_quarter(yaw - target_yaw)))),
            settled=settled,
            aimed_pos=aimed_pos,
            aimed_yaw=aimed_yaw,
            sloppy=miss.sloppy,
        )
        # A noisy release is the human's own miss: whatever physics makes of it (a cube aimed
        # 26 mm off a column's top falls off it: sigma 8 mm, 1 of 200 in sim.noise_study),
        # perception judges it. Only a noiseless placement that misses is the hand's failure.
        from_aim = float(np.linalg.norm(pos - aimed_pos))
        if from_aim > self.config.max_error and miss is NO_ERROR:
            raise PlacementFailed(
                f"{block_id} came to rest {from_aim * 1000:.1f} mm from where it was aimed "
                f"{aimed_pos} (target {target_pos})"
            )
        return placement


def _yaw_of_z_quat(quat: np.ndarray) -> float:
    """Angle of a rotation about z given as a quaternion (w, 0, 0, z)."""
    return float(2.0 * np.arctan2(quat[3], quat[0]))
