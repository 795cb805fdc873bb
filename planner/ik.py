"""Inverse kinematics of the tool site with mink, on an arm-only model.

The IK model is arm.xml with its end effector (jaws.xml or suction.xml) at the flange, the
finger slides removed (jaws frozen at the width of a held cube), plus a fixed set of static
boxes that stand in for the blocks of the structure, so the QP stays 7-dimensional and
collision avoidance sees what the real arm might hit.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import mink
import mujoco
import numpy as np

from planner.arm import ARM_XML, FINGERS, HOME_Q, TCP
from planner.errors import UnreachableTarget
from planner.qp import ik_velocity
from sim.scene import Gripper, compile_spec, compose_spec

MAX_OBSTACLES: int = 16
JOINT_LIMIT_MARGIN: float = 0.02  # rad kept from each joint limit, so integration stays inside
COLLISION_DETECTION_M: float = 0.03  # geom pairs closer than this enter the QP's constraints
SOLVE_DT: float = 0.05  # the QP's step: the velocity it returns is integrated over this (s)
PARKED: np.ndarray = np.array([0.0, 0.0, -10.0])  # where unused obstacle boxes wait
HELD_JAW: float = 0.025  # jaw travel when closed on a 5 cm cube
POSTURE_GAIN: float = 0.1  # fraction of the posture error the null space takes per iteration
IK_DAMPING: float = 1e-6  # Levenberg-Marquardt damping of every QP step, on all joints


@dataclass(frozen=True)
class Obstacle:
    """A box the wrist and jaws must keep clear of (a block of the structure)."""

    pos: np.ndarray
    quat: np.ndarray  # w, x, y, z
    half_size: float


@dataclass(frozen=True)
class IkSolution:
    q: np.ndarray
    position_error: float  # metres
    rotation_error: float  # radians
    iterations: int
    solve_ms: float
    clear: bool = False  # the wrist is far from every obstacle at q (`ArmIk.clear`)


@dataclass
class IkStats:
    """Wall-clock time of every IK solve, for the `place` report."""

    solve_ms: list[float] = field(default_factory=list)


def build_ik_model(edge: float = 0.05, gripper: Gripper = "jaws") -> mujoco.MjModel:
    """arm.xml with its end effector, without the jaws' joints, actuators or keyframes, plus
    MAX_OBSTACLES parked boxes (a fresh copy: ArmIk moves and sizes the boxes)."""
    key = (float(edge), gripper, ARM_XML.stat().st_mtime_ns)
    if key not in _IK_MODELS:
        _IK_MODELS[key] = _compile_ik_model(edge, gripper)
    return copy.copy(_IK_MODELS[key])


_IK_MODELS: dict[tuple[float, str, int], mujoco.MjModel] = {}
"""Compiled IK models (a few ms each, once per episode before)."""


def _compile_ik_model(edge: float, gripper: Gripper) -> mujoco.MjModel:
    spec = compose_spec(ARM_XML, gripper)
    for key in list(spec.keys):
        spec.delete(key)
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for equality in list(spec.equalities):
        spec.delete(equality)
    for tendon in list(spec.tendons):
        spec.delete(tendon)
    for name, side in zip(FINGERS, (1.0, -1.0), strict=True):
        if spec.joint(name) is None:
            continue  # the suction cup has no fingers
        spec.delete(spec.joint(name))
        body = spec.body(name)
        body.pos = [body.pos[0], body.pos[1] + side * HELD_JAW, body.pos[2]]
    # Mocap bodies, because the pose of a static geom cannot be changed after compiling
    # (MuJoCo caches that its frame is the world's).
    for i in range(MAX_OBSTACLES):
        body = spec.worldbody.add_body(name=f"obstacle{i}", mocap=True, pos=PARKED)
        body.add_geom(
            name=f"obstacle{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[edge / 2] * 3,
            contype=1,
            conaffinity=1,
        )
    return compile_spec(spec)


class ArmIk:
    """Solves tool poses for the arm, warm-started, inside limits and clear of obstacles."""

    def __init__(
        self,
        stats: IkStats | None = None,
        position_tolerance: float = 1e-4,
        rotation_tolerance: float = 1e-3,
        accept_position: float = 1e-3,
        accept_rotation: float = math.radians(0.5),
        max_iterations: int = 200,
        clearance: float = 0.004,
        gripper: Gripper = "jaws",
    ) -> None:
        self.model = build_ik_model(gripper=gripper)
        self.stats = stats if stats is not None else IkStats()
        self.position_tolerance = position_tolerance
        self.rotation_tolerance = rotation_tolerance
        # Near the joint-limit margins the QP can settle a few tenths of a millimetre short of
        # the target (measured: 0.3 mm beside the base). That pose is still good to well inside
        # the 2 mm placement budget, and the release is corrected from the block's measured
        # pose; only a solve that stalls beyond these is unreachable.
        self.accept_position = accept_position
        self.accept_rotation = accept_rotation
        self.max_iterations = max_iterations
        self.configuration = mink.Configuration(self.model, HOME_Q.copy())
        self.frame = mink.FrameTask(TCP, "site", position_cost=1.0, orientation_cost=1.0,
                                    lm_damping=1e-3)
        # A light pull to the ready pose picks one configuration out of the 7-DoF arm's
        # one-dimensional null space without moving the tool off its target. It is secondary
        # and gentle: each iteration moves the null space by POSTURE_GAIN of the posture error
        # (with gain 1, all of it: far from the ready pose, a big jump), and once an iteration
        # leaves the tool farther from its target than before, the rest of that solve runs
        # on the frame task alone (see solve). Along a path of solves it still drifts home.
        self.posture = mink.PostureTask(self.model, cost=1e-3, gain=POSTURE_GAIN)
        self.posture.set_target(HOME_Q.copy())
        self._range = (self.model.jnt_range[:, 0].copy(), self.model.jnt_range[:, 1].copy())
        self._obstacle_ids = np.array(
            [self.model.geom(f"obstacle{i}").id for i in range(MAX_OBSTACLES)]
        )
        self._mocap_ids = np.array(
            [self.model.body_mocapid[self.model.body(f"obstacle{i}").id]
             for i in range(MAX_OBSTACLES)]
        )
        wrist = mink.utils.get_subtree_geom_ids(self.model, self.model.body("link6").id)
        self._wrist = np.array(wrist)
        self._placed = 0  # obstacles in use (the first ones; the rest are parked)
        # squared centre distances (wrist geom x obstacle in use) beyond which `clear` holds
        self._clear_beyond_sq = np.empty((len(wrist), 0))
        # Only the wrist, hand and jaws come near the structure: checking them alone keeps
        # the QP small.
        self.limits: list[mink.Limit] = [
            mink.ConfigurationLimit(self.model, min_distance_from_limits=JOINT_LIMIT_MARGIN),
            mink.CollisionAvoidanceLimit(
                self.model,
                geom_pairs=[(wrist, list(self._obstacle_ids))],
                minimum_distance_from_collisions=clearance,
                collision_detection_distance=COLLISION_DETECTION_M,
            ),
        ]

    def set_obstacles(self, obstacles: Sequence[Obstacle]) -> None:
        """Place the obstacle boxes; the rest stay parked below the table."""
        if len(obstacles) > MAX_OBSTACLES:
            raise ValueError(f"at most {MAX_OBSTACLES} obstacles, got {len(obstacles)}")
        data = self.configuration.data
        self._placed = len(obstacles)
        radii = np.array([math.sqrt(3.0) * o.half_size for o in obstacles])  # bounding spheres
        beyond = (self.model.geom_rbound[self._wrist][:, None] + radii[None, :]
                  + COLLISION_DETECTION_M)
        self._clear_beyond_sq = beyond * beyond
        for i, (gid, mocap) in enumerate(zip(self._obstacle_ids, self._mocap_ids, strict=True)):
            if i < len(obstacles):
                data.mocap_pos[mocap] = obstacles[i].pos
                data.mocap_quat[mocap] = obstacles[i].quat
                self.model.geom_size[gid] = obstacles[i].half_size
            else:
                data.mocap_pos[mocap] = PARKED

    def clear(self) -> bool:
        """Whether at the current configuration every wrist geom's bounding sphere is more
        than COLLISION_DETECTION_M from every obstacle's: no collision constraint can be
        active, and no motion shorter than that can reach an obstacle."""
        if self._placed == 0:
            return True
        data = self.configuration.data
        centers = data.mocap_pos[self._mocap_ids[: self._placed]]  # each box's body origin
        gap = data.geom_xpos[self._wrist][:, None, :] - centers[None, :, :]
        return bool(np.all(np.einsum("ijk,ijk->ij", gap, gap) > self._clear_beyond_sq))

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool position and rotation at joint angles q."""
        self.configuration.update(q)
        pose = self.configuration.get_transform_frame_to_world(TCP, "site")
        return pose.translation(), pose.rotation().as_matrix()

    def solve(
        self, position: np.ndarray, rotation: np.ndarray, q_start: np.ndarray
    ) -> IkSolution:
        """Joint angles that put the tool at (position, rotation), starting from q_start
        (clipped to the joint limits).

        Iterates until within (position_tolerance, rotation_tolerance); raises
        UnreachableTarget when the QP stalls outside (accept_position, accept_rotation)
        (joint limits, obstacles or the workspace boundary are in the way).
        """
        start = time.perf_counter()
        target = mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(rotation), position)
        self.frame.set_target(target)
        # a start beyond a joint limit (an extrapolated guess near one) is moved onto it
        self.configuration.update(np.clip(np.asarray(q_start, dtype=float), *self._range))
        dt = SOLVE_DT
        error = self.frame.compute_error(self.configuration)
        pos_err, rot_err = float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))
        last = float(np.linalg.norm(error))
        tasks: list[mink.Task] = [self.frame, self.posture]
        iterations = 0
        while iterations < self.max_iterations:
            iterations += 1
            velocity = ik_velocity(self.configuration, tasks, dt, damping=IK_DAMPING,
                                   limits=self.limits)
            self.configuration.integrate_inplace(velocity, dt)
            error = self.frame.compute_error(self.configuration)
            pos_err, rot_err = float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))
            now = float(np.linalg.norm(error))
            if now > last and len(tasks) > 1:
                # Where the arm is far from the ready pose the posture's null-space step is
                # large, and its curvature pushes the tool off target; left on, it compounds.
                # Beside the base (tool at x = 0.25 m, elbow near its limit) it sent the arm
                # 0.5 rad round its null space within one solve for a 0.1 mm step of the
                # target. Joint interpolation across that jump leaves the tool's line: after
                # a release the open jaws swung 4 cm off it and back onto the cube just
                # placed (3.6 mm error, place trial 49, seed 7); descending and correcting
                # with a cube held, 20-50 mm, towards the table and the neighbours. Without
                # the posture the solve converges next to where it started.
                tasks = [self.frame]
            last = now
            if pos_err < self.position_tolerance and rot_err < self.rotation_tolerance:
                break
        elapsed = (time.perf_counter() - start) * 1e3
        self.stats.solve_ms.append(elapsed)
        if pos_err >= self.accept_position or rot_err >= self.accept_rotation:
            raise UnreachableTarget(
                f"IK stalled {pos_err * 1e3:.1f} mm / {np.degrees(rot_err):.2f} deg from "
                f"tool target {np.round(position, 4).tolist()} after {iterations} iterations"
            )
        return IkSolution(self.configuration.q, pos_err, rot_err, iterations, elapsed,
                          self.clear())
