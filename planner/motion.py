"""Driving the simulated arm: follow joint paths, move the jaws, wait for the servos."""

from __future__ import annotations

import time

import numpy as np

from planner.arm import ArmIndex
from planner.trajectory import JointPath
from sim.world import World

CONTROL_STEPS: int = 5  # physics steps per servo update: 100 Hz at the scene's 2 ms
# The vacuum cup's servo targets change every physics step (500 Hz): at 100 Hz each target
# step jolts the tool (kp times the step), and the jolts shook a held cube off the cup's
# contact layer (measured on a 10 cm lift at 0.1 m/s: at 100 Hz the cube chattered in and out
# of contact by up to 1.3 mm, slid 13 mm and was lost; at 500 Hz it stayed within 0.12 mm).
SUCTION_CONTROL_STEPS: int = 1


class Mover:
    """Sends servo targets to the arm in a World and steps its physics."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.index = ArmIndex.of(world.model)
        self.control_steps = SUCTION_CONTROL_STEPS if self.index.suction else CONTROL_STEPS
        model = world.model
        # A position servo with damping kv (plus the joint's own damping) settles to a lag of
        # (kv + damping) / kp times the joint speed; leading the target by that much removes
        # it (without the lead the tool trails a 5 cm/s descent by about 3 mm).
        kp = model.actuator_gainprm[self.index.actuators, 0]
        kv = -model.actuator_biasprm[self.index.actuators, 2]
        self.lead = (kv + model.dof_damping[self.index.dof]) / kp
        self.physics_wall: float = 0.0  # wall-clock seconds spent inside mj_step
        self.physics_sim: float = 0.0  # simulated seconds advanced

    def _step(self, n: int) -> None:
        start = time.perf_counter()
        self.world.step(n)
        self.physics_wall += time.perf_counter() - start
        self.physics_sim += n * self.world.timestep

    @property
    def q(self) -> np.ndarray:
        return self.index.q(self.world.data)

    @property
    def q_target(self) -> np.ndarray:
        return self.world.data.ctrl[self.index.actuators].copy()

    def follow(self, path: JointPath) -> None:
        """Track a joint path, updating the servo targets every `control_steps` steps."""
        dt = self.control_steps * self.world.timestep
        t = 0.0
        ctrl = self.world.data.ctrl
        while t < path.duration:
            q_now = path.at(t)
            t += dt
            q_next = path.at(t)
            ctrl[self.index.actuators] = q_next + self.lead * (q_next - q_now) / dt
            self._step(self.control_steps)
        ctrl[self.index.actuators] = path.end

    def wait(self, seconds: float) -> None:
        """Hold the current targets."""
        self._step(max(1, round(seconds / self.world.timestep)))

    def converge(self, tolerance: float = 2e-4, max_time: float = 1.0) -> float:
        """Hold targets until every joint is within `tolerance` rad of them; returns the gap."""
        data = self.world.data
        elapsed = 0.0
        gap = float(np.max(np.abs(self.q - self.q_target)))
        while gap > tolerance and elapsed < max_time:
            self._step(CONTROL_STEPS)
            elapsed += CONTROL_STEPS * self.world.timestep
            gap = float(np.max(np.abs(data.qpos[self.index.qpos] - self.q_target)))
        return gap

    def jaws(self, target: float, duration: float) -> None:
        """Ramp the end effector's control (jaw travel, or suction 0..1) linearly to `target`
        over `duration` seconds."""
        ctrl = self.world.data.ctrl
        start = float(ctrl[self.index.gripper])
        steps = max(1, round(duration / (CONTROL_STEPS * self.world.timestep)))
        for k in range(1, steps + 1):
            ctrl[self.index.gripper] = start + (target - start) * k / steps
            self._step(CONTROL_STEPS)
