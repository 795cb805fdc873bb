"""scenarios.kinematics: body poses from qpos and mocap poses, as MuJoCo's own kinematics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from scenarios.kinematics import (
    Kinematics,
    normalized,
    right_product,
    rotate,
    rotation_forms,
    stacked_forms,
)
from scenarios.recording_scene import SceneModel
from sim.world import World

# Every joint type, anchors off the body's origin, bodies rotated in their parents, two joints
# in one body, a mocap body.
ALL_JOINTS = """
<mujoco>
  <worldbody>
    <body name="hand" mocap="true" pos="0.3 0 0.4"/>
    <body name="a" pos="0.1 0.2 0.3" quat="0.9 0.1 0.3 -0.2">
      <joint type="hinge" axis="0.3 1 0.2" pos="0.05 0 0.02" ref="0.3"/>
      <geom size="0.02"/>
      <body name="b" pos="0 0.1 0">
        <joint type="slide" axis="1 0 0.5" pos="0.01 0.02 0"/>
        <joint type="ball" pos="0 0.03 0.01"/>
        <geom size="0.02"/>
        <body name="c" pos="0.02 0 0.05" quat="0 1 0 0">
          <joint type="hinge" axis="0 0 1" pos="0.01 0.01 0"/>
          <geom size="0.02"/>
        </body>
      </body>
    </body>
    <body name="cube" pos="0 0 1"><freejoint/><geom type="box" size="0.05 0.05 0.05"/></body>
  </worldbody>
</mujoco>
"""


def _random_states(model: mujoco.MjModel, count: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    qpos, mpos, mquat, xpos, xquat = [], [], [], [], []
    for _ in range(count):
        data.qpos[:] = model.qpos0 + rng.normal(0.0, 0.5, model.nq)
        data.mocap_pos[:] = rng.normal(0.0, 0.3, (model.nmocap, 3))
        data.mocap_quat[:] = rng.normal(size=(model.nmocap, 4))  # not unit: normalised
        mujoco.mj_kinematics(model, data)
        for store, value in ((qpos, data.qpos), (mpos, data.mocap_pos), (mquat, data.mocap_quat),
                             (xpos, data.xpos), (xquat, data.xquat)):
            store.append(value.copy())
    return tuple(np.array(s) for s in (qpos, mpos, mquat, xpos, xquat))


@pytest.mark.parametrize("which", ["all joints", "the scene"])
def test_body_poses_are_mujocos(which: str) -> None:
    model = (mujoco.MjModel.from_xml_string(ALL_JOINTS) if which == "all joints"
             else World.load().model)
    qpos, mpos, mquat, xpos, xquat = _random_states(model, 50, seed=3)
    for source in (model, SceneModel.of(model)):  # the writer's side has the scene model
        pos, quat = Kinematics(source).body_poses(qpos, mpos, mquat)
        np.testing.assert_allclose(pos, xpos, atol=1e-12)
        np.testing.assert_allclose(quat, xquat, atol=1e-12)  # the same signs, too


def test_one_sample_and_none() -> None:
    model = mujoco.MjModel.from_xml_string(ALL_JOINTS)
    qpos, mpos, mquat, xpos, _ = _random_states(model, 1, seed=5)
    pos, _ = Kinematics(model).body_poses(qpos, mpos, mquat)
    np.testing.assert_allclose(pos, xpos, atol=1e-12)
    pos, quat = Kinematics(model).body_poses(qpos[:0], mpos[:0], mquat[:0])
    assert pos.shape == (0, model.nbody, 3) and quat.shape == (0, model.nbody, 4)


def test_quaternion_helpers() -> None:
    rng = np.random.default_rng(0)
    q = normalized(rng.normal(size=(20, 4)))
    b = normalized(rng.normal(size=4))
    v = rng.normal(size=3)
    expected_product = np.empty((20, 4))
    expected_rotation = np.empty((20, 3))
    for i in range(20):
        mujoco.mju_mulQuat(expected_product[i], q[i], b)
        mujoco.mju_rotVecQuat(expected_rotation[i], v, q[i])
    np.testing.assert_allclose(q @ right_product(b), expected_product, atol=1e-14)
    np.testing.assert_allclose(rotate(q, stacked_forms(rotation_forms(v))), expected_rotation,
                               atol=1e-14)
    np.testing.assert_array_equal(normalized(np.zeros((2, 4))), [[1.0, 0, 0, 0]] * 2)
