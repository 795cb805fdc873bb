"""The IK step solved by DAQP directly: mink.solve_ik's velocity bit for bit, and its failure."""

from __future__ import annotations

import mink
import numpy as np
import pytest

from planner.ik import IK_DAMPING, SOLVE_DT, ArmIk, IkStats, Obstacle
from planner.poses import tool_down
from planner.qp import ik_velocity

EDGE = 0.05


@pytest.fixture(scope="module")
def ik() -> ArmIk:
    return ArmIk(IkStats())


def _random_steps(ik: ArmIk, seed: int, count: int):
    """(tasks, limits) at `count` random arm configurations with random tool targets, half of
    them with cubes beside the wrist, so that the collision rows are live."""
    rng = np.random.default_rng(seed)
    low, high = ik.model.jnt_range[:, 0] + 0.05, ik.model.jnt_range[:, 1] - 0.05
    for k in range(count):
        q = rng.uniform(low, high)
        ik.configuration.update(q)
        tool = ik.configuration.get_transform_frame_to_world("tcp", "site").translation()
        cubes = []
        if k % 2:
            for _ in range(3):  # within the detection distance of the tool, not on it
                offset = rng.normal(size=3)
                offset *= (EDGE + rng.uniform(0.0, 0.02)) / np.linalg.norm(offset)
                cubes.append(Obstacle(tool + offset, np.array([1.0, 0, 0, 0]), EDGE / 2))
        ik.set_obstacles(cubes)
        ik.configuration.update(q)
        target = tool + rng.uniform(-0.05, 0.05, size=3)
        rotation = tool_down(float(rng.uniform(-np.pi, np.pi)))
        ik.frame.set_target(mink.SE3.from_rotation_and_translation(
            mink.SO3.from_matrix(rotation), target))
        tasks = [ik.frame, ik.posture] if k % 3 else [ik.frame]
        yield tasks, ik.limits


def test_the_velocity_is_mink_solve_ik_s_bit_for_bit(ik: ArmIk) -> None:
    live_rows = 0
    for tasks, limits in _random_steps(ik, seed=3, count=60):
        ours = ik_velocity(ik.configuration, tasks, SOLVE_DT, damping=IK_DAMPING, limits=limits)
        theirs = mink.solve_ik(ik.configuration, tasks, SOLVE_DT, "daqp", damping=IK_DAMPING,
                               limits=limits)
        assert np.array_equal(ours, theirs)
        collision = limits[1].compute_qp_inequalities(ik.configuration, SOLVE_DT)
        live_rows += int(np.isfinite(collision.h).sum())
    assert live_rows > 0  # some steps had obstacles in the QP, not only joint limits
    ik.set_obstacles([])


class _Contradiction(mink.Limit):
    """Δq₀ ≤ -1 and -Δq₀ ≤ -1: no step satisfies both."""

    def __init__(self, nv: int) -> None:
        self.nv = nv

    def compute_qp_inequalities(self, configuration: mink.Configuration,
                                dt: float) -> mink.Constraint:
        rows = np.zeros((2, self.nv))
        rows[0, 0], rows[1, 0] = 1.0, -1.0
        return mink.Constraint(G=rows, h=np.array([-1.0, -1.0]))


def test_an_infeasible_step_raises_no_solution_found(ik: ArmIk) -> None:
    ik.configuration.update(ik.posture.target_q)
    limits = [*ik.limits, _Contradiction(ik.model.nv)]
    with pytest.raises(mink.NoSolutionFound):
        ik_velocity(ik.configuration, [ik.frame], SOLVE_DT, damping=IK_DAMPING, limits=limits)


def test_without_active_limits_the_step_is_unconstrained(ik: ArmIk) -> None:
    tasks, _ = next(_random_steps(ik, seed=5, count=1))
    ours = ik_velocity(ik.configuration, tasks, SOLVE_DT, damping=IK_DAMPING, limits=[])
    theirs = mink.solve_ik(ik.configuration, tasks, SOLVE_DT, "daqp", damping=IK_DAMPING,
                           limits=[])
    assert np.array_equal(ours, theirs)
