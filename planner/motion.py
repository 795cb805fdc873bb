"""Driving the simulated arm: follow joint paths, move the jaws, wait for the servos."""

from __future__ import annotations

import time

import numpy as np

from planner.arm import ArmIndex
from planner.trajectory import JointPath
from sim.world import World

# Physics steps per servo-target update along a path: every step (333 Hz at the scene's 3 ms;
# the figures below were measured at the 2 ms step the scene had then).
# At 100 Hz (5 steps) each target step jolts the tool (kp times the step):
# - the jaws' fingers rattled in their difference mode (held only by the soft finger
#   coupling) by up to 10.6 mm during the set-down, and the cube was left 5.8 mm off its
#   target (place trial 676, seed 777, before) or turned 1.5 deg (trial 593); on trials 207,
#   322 and 593 the finger difference fell from 2.0 mm median (10.5 max) to 0.01 mm (3.9 max)
#   at 500 Hz, the worst error from 1.27 mm / 1.54 deg to 0.61 mm / 0.17 deg;
# - a cube on the vacuum cup chattered in and out of contact by up to 1.3 mm on a 10 cm lift
#   at 0.1 m/s, slid 13 mm and was lost; at 500 Hz it stayed within 0.12 mm.
CONTROL_STEPS: int = 1
WAIT_STEPS: int = 5  # physics steps per check while holding still or ramping the gripper


class Mover:
    """Sends servo targets to the arm in a World and steps its physics."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.index = ArmIndex.of(world.model)
        self.control_steps = CONTROL_STEPS
        model = world.model
        # A position servo with damping kv (plus the joint's own damping) settles to a lag of
        # (kv + damping) / kp times the joint speed; leading the target by that much removes
        # it (without the lead the tool trails a 5 cm/s descent by about 3 mm).
        kp = model.actuator_gainprm[self.index.actuators, 0]
        kv = -model.actuator_biasprm[self.index.actuators, 2]
        self.lead = (kv + model.dof_damping[self.index.dof]) / kp
        self.physics_wall: float = 0.0  # wall-clock seconds spent inside mj_step
        self.physics_sim: float = 0.0  # simulated seconds advanced
        self._timestep = world.timestep  # read once: this runs at every physics step

    def _step(self, n: int) -> None:
        start = time.perf_counter()
        self.world.step(n)
        self.physics_wall += time.perf_counter() - start
        self.physics_sim += n * self._timestep

    @property
    def q(self) -> np.ndarray:
        return self.index.q(self.world.data)

    @property
    def q_target(self) -> np.ndarray:
        return self.world.data.ctrl[self.index.actuators].copy()

    def follow(self, path: JointPath) -> None:
        """Track a joint path, updating the servo targets every `control_steps` steps."""
        dt = self.control_steps * self.world.timestep
        ctrl = self.world.data.ctrl
        # The control times 0, dt, 2 dt, ... summed one step at a time, as a running clock
        # would (k * dt rounds differently); every target sampled in one vectorised call.
        count = max(1, int(np.ceil(path.duration / dt)) + 2)
        times = np.concatenate(([0.0], np.add.accumulate(np.full(count, dt))))
        steps = int(np.count_nonzero(times < path.duration))
        targets = path.sample(times[: steps + 1])
        leads = targets[1:] + self.lead * (targets[1:] - targets[:-1]) / dt
        actuators = self.index.actuators
        start = time.perf_counter()
        self.world.drive(actuators, leads[:steps], self.control_steps)
        self.physics_wall += time.perf_counter() - start
        self.physics_sim += steps * self.control_steps * self._timestep
        ctrl[actuators] = path.end

    def wait(self, seconds: float) -> None:
        """Hold the current targets."""
        self._step(max(1, round(seconds / self.world.timestep)))

    def converge(self, tolerance: float = 2e-4, max_time: float = 1.0) -> float:
        """Hold targets until every joint is within `tolerance` rad of them; returns the gap."""
        data = self.world.data
        elapsed = 0.0
        gap = float(np.max(np.abs(self.q - self.q_target)))
        while gap > tolerance and elapsed < max_time:
            self._step(WAIT_STEPS)
            elapsed += WAIT_STEPS * self.world.timestep
            gap = float(np.max(np.abs(data.qpos[self.index.qpos] - self.q_target)))
        return gap

    def jaws(self, target: float, duration: float) -> None:
        """Ramp the end effector's control (jaw travel, or suction 0..1) linearly to `target`
        over `duration` seconds."""
        start = float(self.world.data.ctrl[self.index.gripper])
        steps = max(1, round(duration / (WAIT_STEPS * self.world.timestep)))
        ramp = start + (target - start) * np.arange(1, steps + 1)[:, None] / steps
        begin = time.perf_counter()
        self.world.drive(np.array([self.index.gripper]), ramp, WAIT_STEPS)
        self.physics_wall += time.perf_counter() - begin
        self.physics_sim += steps * WAIT_STEPS * self._timestep
