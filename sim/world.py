"""The MuJoCo world of the block game: load, reset from a seed, step, settle, read the blocks."""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import mujoco
import mujoco.rollout
import numpy as np

from sim.angles import yaw_quat
from sim.errors import NotSettled, SceneError, SupplyEmpty, UnknownBlock
from sim.scene import SCENE_PATH, Gripper, compose, gripper_of

Owner = Literal["human", "robot"]

SUPPLY_SITES: dict[Owner, str] = {"human": "supply_human", "robot": "supply_robot"}
_PREFIXES: dict[str, Owner] = {"cube_h": "human", "cube_r": "robot"}


@dataclass(frozen=True)
class SettleResult:
    """How a call to `World.settle` ended."""

    settled: bool
    time: float
    """Simulated seconds spent in the call."""
    max_speed: float
    """Largest block speed (m/s, rotation counted at the cube's corner) at the end."""


TickListener = Callable[["World"], None]
"""Called with the world after the physics steps it asked for (see `World.add_listener`)."""


@dataclass(frozen=True)
class Samples:
    """A listener's steps in open-loop runs (`World.drive`, `move_mocap`, `step(n)`), in
    order, as the world held them for it (`World.add_listener`): row i is the state after
    step `steps[i]`. Body poses are not in it: they follow from `qpos` and the mocap poses
    (forward kinematics), for whoever needs them. The arrays are the listener's to keep."""

    steps: np.ndarray
    """(n,) physics step counts since the reset."""
    times: np.ndarray
    """(n,) simulated seconds."""
    qpos: np.ndarray
    """(n, nq) joint positions."""
    mocap_pos: np.ndarray
    """(n, nmocap, 3) mocap body positions."""
    mocap_quat: np.ndarray
    """(n, nmocap, 4) mocap body orientations (w, x, y, z)."""


SamplesListener = Callable[["World", Samples], None]
"""Called with the states of the listener's steps in open-loop runs, a batch at a time."""


class _HeldSamples:
    """A listener's samples the world holds until it hands them over, `capacity` rows: the
    step counts, the time and qpos (a state row's head), the mocap positions and quaternions
    (an input row's, side by side in mjtState's order)."""

    def __init__(self, capacity: int, nq: int, nmocap: int) -> None:
        self.count = 0
        self.steps = np.empty(capacity, dtype=np.int64)
        self.state = np.empty((capacity, 1 + nq))
        self.mocap = np.empty((capacity, 7 * nmocap))


@dataclass
class _Listener:
    fn: TickListener
    every: int
    on_samples: SamplesListener | None = None
    held: _HeldSamples | None = None  # with on_samples: its samples not handed over yet


_FULL_STATE = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
_OPEN_LOOP_INPUTS = int(
    mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_EQ_ACTIVE
    | mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT
    | mujoco.mjtState.mjSTATE_USERDATA)
"""The inputs an open-loop run sets at every step: all of them, since `mujoco.rollout` puts
those it is not given back to the model's defaults (the hand's welds would drop, its mocap
body jump home). Applied forces are added where some are set."""
_APPLIED = int(mujoco.mjtState.mjSTATE_QFRC_APPLIED | mujoco.mjtState.mjSTATE_XFRC_APPLIED)
OPEN_LOOP_CHUNK = 720
"""Steps per rollout call of an open-loop run that listeners sample (720 steps of 3 ms: 2.2 s
simulated, 120 samples at 60 Hz). Each return to Python costs (`HELD_SAMPLES`), a larger
buffer of states costs each step: with the samples held, the open-loop runs of recorded
episodes took 0.980, 0.969 and 0.988 of their time with chunks of 240 (three sittings of
30-40 interleaved episodes), with 1440 0.954 and 0.996."""
HELD_SAMPLES = 240
"""Samples the world holds for a listener before it hands them over (`World.add_listener`),
4 s of simulated time at 60 Hz; at least a chunk's, for a listener of every few steps.
Python finds the caches cold after each return from MuJoCo, so the work done there costs
many times its warm cost: a chunk's hand-over (its `Samples`, the listener's call) took
137 us after a 240-step rollout, 16 us after none; holding the chunk's rows costs ~30 us."""


class World:
    """The scene's model and data, with the blocks indexed by id (`cube_h0`, ..., `cube_r5`).

    Observers (recorders, video) listen to the physics through `add_listener`: the world calls
    them every `every` steps and advances in `mj_step(..., nstep=k)` blocks in between, so an
    observer sampling at 60 Hz costs nothing on the other steps; in open-loop runs (`drive`,
    `move_mocap`, `step(n)`) a listener that takes `Samples` gets its steps' states in
    batches (`add_listener`).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> None:
        self.model = model
        self.data = data if data is not None else mujoco.MjData(model)
        self._blocks: dict[str, _BlockIndex] = {}
        for body in range(model.nbody):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) or ""
            owner = _PREFIXES.get(name[:6])
            if owner is None or not name[6:].isdigit():
                continue
            jnt = int(model.body_jntadr[body])
            if jnt < 0 or model.jnt_type[jnt] != mujoco.mjtJoint.mjJNT_FREE:
                raise SceneError(f"block {name!r} has no free joint")
            self._blocks[name] = _BlockIndex(
                body=body,
                qpos=int(model.jnt_qposadr[jnt]),
                qvel=int(model.jnt_dofadr[jnt]),
                owner=owner,
                edge=_cube_edge(model, body, name),
            )
        for owner, site in SUPPLY_SITES.items():
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site) < 0:
                raise SceneError(f"scene has no supply site {site!r} for the {owner}")
        if not self._blocks:
            raise SceneError("scene has no blocks named cube_h<i> / cube_r<i>")
        self._home = {
            b: (model.qpos0[i.qpos : i.qpos + 3].copy(), model.qpos0[i.qpos + 3 : i.qpos + 7])
            for b, i in self._blocks.items()
        }
        self._all_dofs = np.array([i.qvel for i in self._blocks.values()], dtype=int)
        self._all_radii = np.array([i.edge for i in self._blocks.values()]) * np.sqrt(3.0) / 2.0
        # qvel indices of every block's linear (n, 3) and angular (n, 3) velocity, for one
        # fancy-indexing read per call instead of six
        self._all_lin = self._all_dofs[:, None] + np.arange(3)
        self._all_ang = self._all_dofs[:, None] + np.arange(3, 6)
        # The scene's noslip iterations serve the arm's friction grasp (assets/scene.xml);
        # they are on only while it holds a cube (`hold_by_friction`), elsewhere they cost a
        # quarter of each step and the hand's weld and resting cubes do not need them.
        self.grasp_noslip_iterations = int(model.opt.noslip_iterations)
        model.opt.noslip_iterations = 0
        self.rng = np.random.default_rng(0)
        self.steps = 0
        """Physics steps taken since the last reset."""
        self._listeners: list[_Listener] = []
        self._holding = False  # whether some listener's samples are held (`add_listener`)
        self._mocap_at: dict[int, tuple[int, int]] = {}  # by input spec: `_mocap_columns`
        self._next_due: float = math.inf  # the step count at which a listener is next due
        self._state0 = np.empty(mujoco.mj_stateSize(model, _FULL_STATE))  # an open loop's start
        self._warm0 = np.empty(model.nv)
        # a chunk's states (rollout writes one a step), reused from run to run
        self._states = np.empty((1, OPEN_LOOP_CHUNK, self._state0.size))
        # on the calling thread (no pool to start); one per world, as worlds may live on
        # threads of their own
        self._rollout = mujoco.rollout.Rollout(nthread=0)

    @classmethod
    def load(cls, path: str | Path | None = None, *, gripper: Gripper = "jaws") -> World:
        """Compile a scene file (default: assets/scene.xml) with the arm's end effector
        (`"jaws"`, the default, or `"suction"`) attached at its flange, and reset it with
        seed 0. A file without the arm's flange site loads as it is."""
        path = Path(path) if path is not None else SCENE_PATH
        key = _source_key(path, gripper)
        model = _COMPILED.get(key)
        if model is None:
            try:
                spec = mujoco.MjSpec.from_file(str(path))
            except ValueError as exc:
                raise SceneError(f"cannot load scene {path}: {exc}") from exc
            model = compose(path, gripper) if spec.site("flange") is not None else spec.compile()
            _COMPILED.clear()  # one scene at a time is what episodes and sweeps load
            _COMPILED[key] = model
        world = cls(copy.copy(model))  # a World changes its model (options, the hand's welds)
        world.reset(0)
        return world

    @property
    def gripper(self) -> Gripper:
        """The arm's end effector in this world: `"jaws"` or `"suction"`."""
        return gripper_of(self.model)

    # --- blocks ---------------------------------------------------------------------------

    def block_ids(self, owner: Owner | None = None) -> tuple[str, ...]:
        """Every block id, human's first, in index order; or one owner's blocks."""
        ids = sorted(self._blocks, key=lambda b: (b[5] != "h", int(b[6:])))
        return tuple(b for b in ids if owner is None or self._blocks[b].owner == owner)

    def owner(self, block_id: str) -> Owner:
        """Whose block this is: `"human"` or `"robot"`."""
        return self._index(block_id).owner

    def body_id(self, block_id: str) -> int:
        """The MuJoCo body id of a block."""
        return self._index(block_id).body

    def block_edge(self, block_id: str) -> float:
        """Edge length of a block's cube (from its box geom; the scene's cubes are 0.05 m)."""
        return self._index(block_id).edge

    def block_pose(self, block_id: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3) and orientation quaternion (w, x, y, z) of a block's centre."""
        adr = self._index(block_id).qpos
        return self.data.qpos[adr : adr + 3].copy(), self.data.qpos[adr + 3 : adr + 7].copy()

    def block_velocity(self, block_id: str) -> tuple[np.ndarray, np.ndarray]:
        """Linear velocity (world frame) and angular velocity (block frame) of a block."""
        adr = self._index(block_id).qvel
        return self.data.qvel[adr : adr + 3].copy(), self.data.qvel[adr + 3 : adr + 6].copy()

    def block_speed(self, block_id: str) -> float:
        """Bound on the speed of a block's fastest point: |v| + |w| * (half diagonal)."""
        lin, ang = self.block_velocity(block_id)
        half_diagonal = self.block_edge(block_id) * np.sqrt(3.0) / 2.0
        return float(np.linalg.norm(lin) + np.linalg.norm(ang) * half_diagonal)

    def max_block_speed(self, block_ids: tuple[str, ...] | None = None) -> float:
        """The largest `block_speed` over some blocks (default: all), computed in one go."""
        if block_ids is None:
            lin_idx, ang_idx, radii = self._all_lin, self._all_ang, self._all_radii
        else:
            dofs = np.array([self._index(b).qvel for b in block_ids], dtype=int)
            radii = np.array([self._index(b).edge for b in block_ids]) * np.sqrt(3.0) / 2.0
            lin_idx, ang_idx = dofs[:, None] + np.arange(3), dofs[:, None] + np.arange(3, 6)
        if radii.size == 0:
            return 0.0
        qvel = self.data.qvel
        lin_v, ang_v = qvel[lin_idx], qvel[ang_idx]
        # the squares summed in the order x, y, z, as a scalar loop would (bit-identical)
        lin = np.sqrt(lin_v[:, 0] * lin_v[:, 0] + lin_v[:, 1] * lin_v[:, 1]
                      + lin_v[:, 2] * lin_v[:, 2])
        ang = np.sqrt(ang_v[:, 0] * ang_v[:, 0] + ang_v[:, 1] * ang_v[:, 1]
                      + ang_v[:, 2] * ang_v[:, 2])
        return float(np.max(lin + ang * radii))

    def home_pose(self, block_id: str) -> tuple[np.ndarray, np.ndarray]:
        """A block's home pose in its supply row (as the scene file defines it)."""
        self._index(block_id)
        pos, quat = self._home[block_id]
        return pos.copy(), np.array(quat)

    def set_block_pose(
        self, block_id: str, pos: np.ndarray, quat_wxyz: np.ndarray | None = None
    ) -> None:
        """Teleport a block (zero velocity), for setting up situations; not for play."""
        index = self._index(block_id)
        quat = np.array([1.0, 0.0, 0.0, 0.0]) if quat_wxyz is None else np.asarray(quat_wxyz)
        self.data.qpos[index.qpos : index.qpos + 3] = pos
        self.data.qpos[index.qpos + 3 : index.qpos + 7] = quat / np.linalg.norm(quat)
        self.data.qvel[index.qvel : index.qvel + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def supply_site(self, owner: Owner) -> tuple[np.ndarray, np.ndarray]:
        """Centre (3) and half sizes (3) of an owner's supply area (an axis-aligned box site)."""
        site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, SUPPLY_SITES[owner])
        return self.data.site_xpos[site].copy(), self.model.site_size[site].copy()

    def next_block(self, owner: Owner) -> str:
        """The first of an owner's blocks still on its supply area."""
        for block_id in self.block_ids(owner):
            if self.on_supply(block_id):
                return block_id
        raise SupplyEmpty(f"the {owner}'s supply is empty")

    def on_supply(self, block_id: str) -> bool:
        """Whether a block's centre lies over its own owner's supply area (any height)."""
        centre, half = self.supply_site(self.owner(block_id))
        pos, _ = self.block_pose(block_id)
        return bool(np.all(np.abs(pos[:2] - centre[:2]) <= half[:2]))

    # --- the arm's grasp ---------------------------------------------------------------------

    def hold_by_friction(self, holding: bool) -> None:
        """Switch the noslip pass of the constraint solver on while the arm's end effector
        grips a cube (from the closing of the grip to its opening), off otherwise."""
        self.model.opt.noslip_iterations = self.grasp_noslip_iterations if holding else 0

    @property
    def holding_by_friction(self) -> bool:
        """Whether the noslip pass is on (see `hold_by_friction`)."""
        return bool(self.model.opt.noslip_iterations)

    # --- time -----------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulated time (seconds)."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """Physics timestep (seconds)."""
        return float(self.model.opt.timestep)

    def reset(self, seed: int = 0, *, jitter_m: float = 0.0, jitter_yaw_deg: float = 0.0) -> None:
        """Reset the world: arm at its home keyframe (if any), every block at its home pose.

        With jitter, each block's home x, y move by up to `jitter_m` and its yaw by up to
        `jitter_yaw_deg`, drawn from `seed`; `self.rng` is re-seeded with it either way.
        """
        self.hand_over()  # the samples before the reset belong to the run before it
        self.rng = np.random.default_rng(seed)
        self.steps = 0
        self.hold_by_friction(False)
        self._schedule()
        key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "home")
        if key >= 0:
            mujoco.mj_resetDataKeyframe(self.model, self.data, key)
        else:
            mujoco.mj_resetData(self.model, self.data)
        for block_id in self.block_ids():
            pos, quat = self.home_pose(block_id)
            if jitter_m > 0.0:
                pos[:2] += self.rng.uniform(-jitter_m, jitter_m, size=2)
            if jitter_yaw_deg > 0.0:
                yaw = np.deg2rad(self.rng.uniform(-jitter_yaw_deg, jitter_yaw_deg))
                mujoco.mju_mulQuat(quat, yaw_quat(yaw), quat.copy())
            index = self._blocks[block_id]
            self.data.qpos[index.qpos : index.qpos + 3] = pos
            self.data.qpos[index.qpos + 3 : index.qpos + 7] = quat
        if key < 0:
            self._hold_position_servos()
        mujoco.mj_forward(self.model, self.data)

    def add_listener(self, fn: TickListener, every: int = 1,
                     on_samples: SamplesListener | None = None) -> None:
        """Call `fn(world)` after every `every`-th physics step (counted from the reset).

        With `on_samples`, open-loop runs (`drive`, `move_mocap`, `step(n)`) do not step one
        step at a time to call `fn` at each (while every listener has `on_samples`): the world
        keeps the states of the listener's steps and hands them over in order, as
        `on_samples(world, samples)`, once it holds `HELD_SAMPLES` of them (or a chunk's, if
        more), before it next calls `fn`, when the listener is removed or the world reset,
        and at `hand_over()`, which whoever reads the world alongside the samples calls
        first."""
        if every < 1:
            raise ValueError(f"a listener's interval must be at least 1 step, got {every}")
        held = (None if on_samples is None else
                _HeldSamples(_held_capacity(every), self.model.nq, self.model.nmocap))
        self._listeners.append(_Listener(fn, int(every), on_samples, held))
        self._schedule()

    def remove_listener(self, fn: TickListener) -> None:
        """Stop calling `fn` (its held samples handed over first)."""
        for item in self._listeners:
            if item.fn is fn:
                self._hand_over(item)
        self._listeners = [item for item in self._listeners if item.fn is not fn]
        self._schedule()

    def hand_over(self) -> None:
        """Hand every listener the samples the world holds for it (`add_listener`)."""
        if self._holding:
            for item in list(self._listeners):  # a listener may add or remove listeners
                self._hand_over(item)
            self._holding = False

    def _hand_over(self, item: _Listener) -> None:
        held = item.held
        if held is None or held.count == 0 or item.on_samples is None:
            return
        n, model = held.count, self.model
        item.held = _HeldSamples(len(held.steps), model.nq, model.nmocap)  # theirs to keep
        nmocap = model.nmocap
        item.on_samples(self, Samples(
            steps=held.steps[:n], times=held.state[:n, 0], qpos=held.state[:n, 1:],
            mocap_pos=held.mocap[:n, : 3 * nmocap].reshape(n, nmocap, 3),
            mocap_quat=held.mocap[:n, 3 * nmocap :].reshape(n, nmocap, 4)))

    def _schedule(self) -> None:
        """The next step count at which some listener is due (inf: none)."""
        steps, due = self.steps, math.inf
        for item in self._listeners:  # a plain loop: this runs at every listener's step
            due = min(due, steps + item.every - steps % item.every)
        self._next_due = due

    def _call_listeners(self) -> None:
        """At a step where some listener is due: schedule the next due step, then call those
        due now."""
        if self._holding:  # samples first: a listener sees its steps in order
            self.hand_over()
        steps = self.steps
        if len(self._listeners) == 1:  # the usual case, at every sample: no loops
            item = self._listeners[0]  # due now (steps is a multiple of its interval)
            self._next_due = steps + item.every
            item.fn(self)
            return
        self._schedule()
        for item in self._listeners:
            if steps % item.every == 0:
                item.fn(self)

    def step(self, n: int = 1) -> None:
        """Advance the physics by n timesteps, calling listeners at their steps (or, if
        they all take `Samples`, an open-loop run of the inputs as they are, its samples held:
        see `add_listener` and `move_mocap`)."""
        if self.steps + n < self._next_due:  # no listener due: one call, no bookkeeping
            mujoco.mj_step(self.model, self.data, nstep=n)
            self.steps += n
            return
        if n > 1 and not self._plain_listener_due(n):
            self._run_open_loop(*self._open_loop_inputs(n))
            return
        while n > 0:
            block = int(min(self._next_due - self.steps, n))
            mujoco.mj_step(self.model, self.data, nstep=block)
            self.steps += block
            n -= block
            if self.steps >= self._next_due:
                self._call_listeners()

    def drive(self, actuators: np.ndarray, targets: np.ndarray, steps_per_row: int = 1) -> None:
        """`steps_per_row` physics steps per row of `targets` (k, len(actuators)), the row
        written to those actuators' controls first: a servo path sampled at the physics rate
        (or every few steps). An open-loop run (see `move_mocap`)."""
        ids = np.asarray(actuators, dtype=int)
        rows = np.asarray(targets, dtype=float)
        if len(rows) == 0:
            return
        if steps_per_row != 1:
            rows = np.repeat(rows, steps_per_row, axis=0)
        inputs, spec = self._open_loop_inputs(len(rows))
        inputs[:, ids] = rows  # the controls lead every input row (mjtState's order)
        self._run_open_loop(inputs, spec)

    def move_mocap(self, mocap: int, positions: np.ndarray, quats: np.ndarray) -> None:
        """One physics step per pose of mocap body number `mocap`: positions (k, 3) and
        quaternions (k, 4, w x y z), each written before its step.

        Like `drive`, an open-loop run: its steps run inside MuJoCo (`mujoco.rollout`, no
        Python between them, the same states bit for bit), and listeners that take
        `Samples` get the states of their steps in batches (`add_listener`).
        While a listener without `on_samples` is due, the run goes step by step instead and
        calls it at its steps."""
        positions, quats = np.asarray(positions, dtype=float), np.asarray(quats, dtype=float)
        if len(positions) == 0:
            return
        inputs, spec = self._open_loop_inputs(len(positions))
        pos_at, quat_at = self._mocap_columns(spec)
        inputs[:, pos_at + 3 * mocap : pos_at + 3 * mocap + 3] = positions
        inputs[:, quat_at + 4 * mocap : quat_at + 4 * mocap + 4] = quats
        self._run_open_loop(inputs, spec)

    def settle(
        self,
        max_time: float = 3.0,
        *,
        speed_tol: float = 2e-3,
        hold_time: float = 0.05,
        block_ids: tuple[str, ...] | None = None,
        raise_on_timeout: bool = False,
    ) -> SettleResult:
        """Step until every block (or the given ones) stays slower than `speed_tol` m/s.

        The blocks must stay slow for `hold_time` seconds in a row. Returns how long it took;
        with `raise_on_timeout`, raises `NotSettled` instead of returning `settled=False`.
        """
        data = self.data
        start = float(data.time)
        hold_steps = max(1, round(hold_time / self.timestep))
        still = 0
        speed = self.max_block_speed(block_ids)
        while True:
            if speed <= speed_tol:
                still += 1
                if still >= hold_steps:
                    return SettleResult(True, float(data.time) - start, speed)
            else:
                still = 0
            if float(data.time) - start >= max_time:
                if raise_on_timeout:
                    raise NotSettled(f"blocks still move at {speed:.4f} m/s after {max_time} s")
                return SettleResult(False, float(data.time) - start, speed)
            self.step()
            speed = self.max_block_speed(block_ids)

    # --- internals ------------------------------------------------------------------------

    def _index(self, block_id: str) -> _BlockIndex:
        try:
            return self._blocks[block_id]
        except KeyError:
            raise UnknownBlock(f"no block {block_id!r}; blocks are {self.block_ids()}") from None

    def _hold_position_servos(self) -> None:
        """Set each joint position servo's target to its joint's current position."""
        for act in range(self.model.nu):
            is_joint = self.model.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT
            is_servo = self.model.actuator_biastype[act] == mujoco.mjtBias.mjBIAS_AFFINE
            if is_joint and is_servo and self.model.actuator_biasprm[act, 1] != 0.0:
                joint = self.model.actuator_trnid[act, 0]
                self.data.ctrl[act] = self.data.qpos[self.model.jnt_qposadr[joint]]

    def _plain_listener_due(self, steps: int) -> bool:
        """Whether a listener without `on_samples` is due in the next `steps` steps."""
        return self.steps + steps >= self._next_due and any(
            item.on_samples is None for item in self._listeners)

    def _open_loop_inputs(self, steps: int) -> tuple[np.ndarray, int]:
        """The inputs of `steps` open-loop steps as they are now, one row a step, for the
        caller to change, and their `mjtState` spec."""
        data = self.data
        applied = bool(data.qfrc_applied.any() or data.xfrc_applied.any())
        spec = _OPEN_LOOP_INPUTS | (_APPLIED if applied else 0)
        row = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, data, row, spec)
        return np.tile(row, (steps, 1)), spec

    def _mocap_columns(self, spec: int) -> tuple[int, int]:
        """Where the mocap positions and quaternions start in an input row of `spec`."""
        columns = self._mocap_at.get(spec)
        if columns is None:
            model = self.model
            pos_bit = int(mujoco.mjtState.mjSTATE_MOCAP_POS)
            quat_bit = int(mujoco.mjtState.mjSTATE_MOCAP_QUAT)
            columns = self._mocap_at[spec] = (mujoco.mj_stateSize(model, spec & (pos_bit - 1)),
                                              mujoco.mj_stateSize(model, spec & (quat_bit - 1)))
        return columns

    def _run_open_loop(self, inputs: np.ndarray, spec: int) -> None:
        """Step once per row of `inputs` inside MuJoCo. Where listeners are due in the run, it
        goes in chunks of `OPEN_LOOP_CHUNK` steps, each recording its states, and holds
        those listeners' samples after each chunk (`_hold_samples`); where one of them takes
        no samples, step by step instead. Listeners added during the run take part from the
        next one."""
        count = len(inputs)
        if self._plain_listener_due(count):
            self._step_through(inputs, spec)
            return
        inputs = np.ascontiguousarray(inputs)
        if self.steps + count < self._next_due:
            taken = self._roll(inputs, spec, None)
            if taken < count:
                self._step_through(inputs[taken:], spec)
            return
        done = 0
        while done < count:
            part = inputs[done : done + OPEN_LOOP_CHUNK]
            states = self._states[:, : len(part)]
            start = self.steps
            taken = self._roll(part, spec, states)
            done += taken
            if self.steps >= self._next_due:
                self._schedule()
                self._hold_samples(start, states[0, :taken], part[:taken], spec)
            if taken < len(part):
                self._step_through(inputs[done:], spec)
                return

    def _roll(self, inputs: np.ndarray, spec: int, states: np.ndarray | None) -> int:
        """One `mujoco.rollout` of `inputs` from the world's state, its states into `states`
        (1, len(inputs), nstate) if given; returns the steps it took.

        Rollout clears MuJoCo's warning counters at its start and stops after a step that
        raised a warning (the states after it are copies): the counters are added back to
        those before, and the steps taken counted from the simulated time."""
        model, data = self.model, self.data
        counts = data.warning.number  # a view of the counters (each `data.warning[i]` ~16 us)
        before = counts.copy()
        time0 = float(data.time)
        mujoco.mj_getState(model, data, self._state0, _FULL_STATE)
        self._warm0[:] = data.qacc_warmstart  # rollout starts from it, as the next step would
        self._rollout.rollout([model], [data], self._state0[None], inputs[None],
                              control_spec=spec, skip_checks=True, nstep=len(inputs),
                              initial_warmstart=self._warm0[None], state=states)
        taken = len(inputs)
        if counts.any():
            taken = round((float(data.time) - time0) / float(model.opt.timestep))
        counts += before
        self.steps += taken
        return taken

    def _step_through(self, inputs: np.ndarray, spec: int) -> None:
        """Open-loop steps one at a time, the listeners called at their steps (a run with a
        listener that takes no samples, or the rest of one that rollout stopped)."""
        model, data = self.model, self.data
        for row in inputs:
            mujoco.mj_setState(model, data, row, spec)
            mujoco.mj_step(model, data)
            self.steps += 1
            if self.steps >= self._next_due:
                self._call_listeners()

    def _hold_samples(self, start: int, states: np.ndarray, inputs: np.ndarray,
                      spec: int) -> None:
        """Keep, for each listener that takes samples, the states of its steps in the chunk
        that began after step `start` (`states` and `inputs` row by row): strided copies into
        its held arrays, handed over once full. Little Python runs here, where the caches are
        cold (`HELD_SAMPLES`): three copies a listener (five took ~90 us a chunk)."""
        pos_at, quat_at = self._mocap_columns(spec)  # quat_at is pos_at + 3 nmocap
        head, mocap_end = 1 + self.model.nq, quat_at + 4 * self.model.nmocap
        count = len(states)
        for item in list(self._listeners):  # a hand-over may add or remove listeners
            held = item.held
            if held is None:
                continue
            first = item.every - 1 - start % item.every  # the row of its first step in it
            if first >= count:
                continue
            n = (count - 1 - first) // item.every + 1
            if held.count + n > len(held.steps):
                self._hand_over(item)
                held = item.held
                assert held is not None
            rows, at = slice(first, count, item.every), slice(held.count, held.count + n)
            held.steps[at] = np.arange(start + first + 1, start + count + 1, item.every)
            held.state[at] = states[rows, :head]  # the time, then qpos
            held.mocap[at] = inputs[rows, pos_at:mocap_end]
            held.count += n
            self._holding = True


def _held_capacity(every: int) -> int:
    """The samples held for a listener of every `every` steps: `HELD_SAMPLES`, or a chunk's
    if more (a chunk's samples are held in one go)."""
    return max(HELD_SAMPLES, -(-OPEN_LOOP_CHUNK // every))


_COMPILED: dict[tuple[object, ...], mujoco.MjModel] = {}
"""The last scene compiled, by `_source_key`: compiling costs ~5 ms of each episode's start,
a copy 0.4 ms."""


def _source_key(path: Path, gripper: Gripper) -> tuple[object, ...]:
    """What a compiled scene depends on: the file, its folder's MJCF files (the included arm
    and the end effectors live beside it) and their modification times, the gripper."""
    folder = path.resolve().parent
    stamps = tuple(sorted((f.name, f.stat().st_mtime_ns) for f in folder.glob("*.xml")))
    return (str(path.resolve()), gripper, stamps)


@dataclass(frozen=True)
class _BlockIndex:
    body: int
    qpos: int
    qvel: int
    owner: Owner
    edge: float


def _cube_edge(model: mujoco.MjModel, body: int, name: str) -> float:
    """Edge of the cube geom that shares the block body's name."""
    geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    if (
        geom < 0
        or model.geom_bodyid[geom] != body
        or model.geom_type[geom] != mujoco.mjtGeom.mjGEOM_BOX
    ):
        raise SceneError(f"block {name!r} has no box geom of the same name")
    size = model.geom_size[geom]
    if not np.allclose(size, size[0]):
        raise SceneError(f"block {name!r} is not a cube: half sizes {size}")
    return float(2.0 * size[0])
