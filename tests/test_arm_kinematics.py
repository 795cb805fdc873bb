"""The arm's kinematics against the Franka Panda's published (modified, Craig) DH parameters."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from planner.arm import ACTUATORS, ARM_XML, FINGERS, HOME_Q, JOINTS, ArmIndex, set_home
from sim.scene import compose

# Panda DH (Craig's convention): a_{i-1}, d_i, alpha_{i-1}; then the flange, 0.107 along z7.
PANDA_DH: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
)
FLANGE = 0.107
PANDA_LIMITS = np.array(
    [
        [-2.8973, 2.8973],
        [-1.7628, 1.7628],
        [-2.8973, 2.8973],
        [-3.0718, -0.0698],
        [-2.8973, 2.8973],
        [-0.0175, 3.7525],
        [-2.8973, 2.8973],
    ]
)


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _trans(x: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[0, 3], t[2, 3] = x, z
    return t


def panda_flange(q: np.ndarray) -> np.ndarray:
    """World pose (4x4) of the flange from the published DH table."""
    t = np.eye(4)
    for (a, d, alpha), qi in zip(PANDA_DH, q, strict=True):
        t = t @ _rot_x(alpha) @ _trans(a, 0.0) @ _rot_z(qi) @ _trans(0.0, d)
    return t @ _trans(0.0, FLANGE)


@pytest.fixture(scope="module")
def arm() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = compose(ARM_XML, "jaws")
    return model, mujoco.MjData(model)


def test_names_follow_the_contract(arm: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, _ = arm
    # Name lookups raise KeyError when a name is missing; check what the names are attached to.
    assert len(JOINTS) == 7 and len(ACTUATORS) == 7 and len(FINGERS) == 2
    for name in JOINTS:
        assert model.joint(name).type == mujoco.mjtJoint.mjJNT_HINGE, name
    for name in FINGERS:
        assert model.joint(name).type == mujoco.mjtJoint.mjJNT_SLIDE, name
    for actuator, joint in zip(ACTUATORS, JOINTS, strict=True):
        # Each arm actuator drives its own joint, in order.
        assert model.actuator(actuator).trntype == mujoco.mjtTrn.mjTRN_JOINT
        assert model.actuator(actuator).trnid[0] == model.joint(joint).id, actuator
    assert model.actuator("gripper").trntype == mujoco.mjtTrn.mjTRN_TENDON
    # The tool centre point rides on the wrist: its body descends from link7.
    body, chain = int(model.site("tcp").bodyid[0]), []
    while body != 0:
        chain.append(body)
        body = int(model.body_parentid[body])
    assert model.body("link7").id in chain
    assert model.body("link0").parentid[0] == 0  # the base hangs off the world body
    assert np.allclose(model.body("link0").pos, 0.0)


def test_joint_ranges_are_the_pandas(arm: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, _ = arm
    ranges = np.array([model.joint(n).range for n in JOINTS])
    assert np.allclose(ranges, PANDA_LIMITS, atol=1e-6)
    ctrl = np.array([model.actuator(n).ctrlrange for n in ACTUATORS])
    assert np.allclose(ctrl, PANDA_LIMITS, atol=1e-6)


def test_flange_matches_published_dh_at_random_angles(
    arm: tuple[mujoco.MjModel, mujoco.MjData],
) -> None:
    model, data = arm
    idx = ArmIndex.of(model)
    flange = model.body("gripper_base").id
    rng = np.random.default_rng(4)
    for _ in range(200):
        q = rng.uniform(PANDA_LIMITS[:, 0], PANDA_LIMITS[:, 1])
        data.qpos[idx.qpos] = q
        mujoco.mj_kinematics(model, data)
        expected = panda_flange(q)
        assert np.allclose(data.xpos[flange], expected[:3, 3], atol=1e-9)
        # The hand is turned -45 deg about the flange axis, as on the Panda.
        hand_in_flange = expected[:3, :3].T @ data.xmat[flange].reshape(3, 3)
        assert np.allclose(hand_in_flange, _rot_z(-np.pi / 4)[:3, :3], atol=1e-9)


def test_dh_reference_is_not_trivially_satisfied() -> None:
    # The zero pose of the published table: flange straight up at 0.333 + 0.316 + 0.384 - 0.107
    # (the last link folds back), offset 0.088 along x.
    t = panda_flange(np.zeros(7))
    assert np.allclose(t[:3, 3], [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-12)


def test_home_points_the_tool_down_over_the_table(
    arm: tuple[mujoco.MjModel, mujoco.MjData],
) -> None:
    model, data = arm
    set_home(model, data)
    pos, rot = ArmIndex.of(model).tcp_pose(data)
    assert np.allclose(rot[:, 2], [0.0, 0.0, -1.0], atol=1e-6)
    assert 0.25 < pos[0] < 0.4 and abs(pos[1]) < 1e-6 and pos[2] > 0.3
    key = model.key("home")
    assert np.allclose(model.key_qpos[key.id][:7], HOME_Q, atol=1e-4)


def test_jaws_open_past_a_cube_with_margin(arm: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = arm
    idx = ArmIndex.of(model)
    set_home(model, data)
    left, right = model.geom("finger_left_pad").id, model.geom("finger_right_pad").id
    for geom in (left, right):
        assert model.geom_condim[geom] == 4
        assert model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX
    centres = np.linalg.norm(data.geom_xpos[left] - data.geom_xpos[right])
    gap = centres - 2 * model.geom_size[left][1]
    assert gap > 0.05 + 0.02
    assert idx.jaw(data) == pytest.approx(0.04)


def test_arm_holds_still_without_warnings(arm: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = arm
    set_home(model, data)
    mujoco.mj_step(model, data, nstep=1000)
    idx = ArmIndex.of(model)
    assert np.max(np.abs(idx.q(data) - HOME_Q)) < 1e-3  # gravity compensation holds it
    assert all(w.number == 0 for w in data.warning)
