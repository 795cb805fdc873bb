"""Every file in assets/ compiles, and so does the scene with each end effector attached; each
simulates with control noise without any MuJoCo warning, and the full scene has the names and
settings the layout promises, for both grippers."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # read when mujoco is imported: before the import

import mujoco
import numpy as np
import pytest

from sim.scene import ARM_PATH, GRIPPERS, compose

ASSETS = Path(__file__).resolve().parents[1] / "assets"
SCENE_FILES = sorted(ASSETS.glob("*.xml"))
SIM_SECONDS = 3.0
NOISE = 0.02
"""Control noise: standard deviation as a fraction of each actuator's control range."""


def _load(path: Path) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(path))


# Each file on its own, the arm with each end effector, and the scene with each.
MODELS: dict[str, object] = {
    **{p.name: (lambda p=p: _load(p)) for p in SCENE_FILES},
    **{f"arm+{g}": (lambda g=g: compose(ARM_PATH, g)) for g in GRIPPERS},
    **{f"scene+{g}": (lambda g=g: compose(ASSETS / "scene.xml", g)) for g in GRIPPERS},
}


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {
        mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number
    }


def test_there_are_scene_files() -> None:
    # An empty glob would turn the parametrized test below into one skip.
    assert ASSETS / "scene.xml" in SCENE_FILES


@pytest.mark.parametrize("name", list(MODELS))
def test_simulates_without_warnings(name: str) -> None:
    model = MODELS[name]()  # type: ignore[operator]
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    if key >= 0:
        mujoco.mj_resetDataKeyframe(model, data, key)
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange.T if model.nu else (np.zeros(0), np.zeros(0))
    base = data.ctrl.copy()
    while data.time < SIM_SECONDS:
        noise = rng.normal(0.0, NOISE, size=model.nu) * (high - low)
        data.ctrl[:] = np.clip(base + noise, low, high)
        mujoco.mj_step(model, data, nstep=10)
        assert np.all(np.isfinite(data.qpos)), f"{name}: state diverged at t={data.time}"
    assert _warnings(data) == {}, f"{name} warned: {_warnings(data)}"


@pytest.fixture(scope="module", params=GRIPPERS)
def scene(request: pytest.FixtureRequest) -> mujoco.MjModel:
    return compose(ASSETS / "scene.xml", request.param)


@pytest.fixture(scope="module")
def jaws_scene() -> mujoco.MjModel:
    return compose(ASSETS / "scene.xml", "jaws")


def test_home_keyframe_sets_each_gripper_at_rest(scene: mujoco.MjModel) -> None:
    key = scene.key("home").id
    names = {scene.actuator(i).name for i in range(scene.nu)}
    if "suction" in names:
        assert scene.key_ctrl[key, scene.actuator("suction").id] == 0.0  # suction off
        assert scene.actuator_trntype[scene.actuator("suction").id] == mujoco.mjtTrn.mjTRN_BODY
        assert "finger_left" not in {scene.joint(i).name for i in range(scene.njnt)}
    else:
        for finger in ("finger_left", "finger_right"):
            assert scene.key_qpos[key, scene.joint(finger).qposadr[0]] == pytest.approx(0.04)
        assert scene.key_ctrl[key, scene.actuator("gripper").id] == pytest.approx(0.04)
    assert scene.site("tcp").id >= 0 and scene.body("gripper_base").id >= 0


def test_cup_detects_contacts_before_touching_without_pushing() -> None:
    # The cup's 3 mm detection layer is `gap` (inactive contacts the adhesion pulls through),
    # not `margin` (which would push the cube off at 3 mm): a cube 1.5 mm below the pad has
    # contacts with the cup, all inactive.
    model = compose(ASSETS / "scene.xml", "suction")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    cup = model.geom("suction_cup").id
    cube = model.body("cube_r0").id
    out = data.geom_xmat[cup].reshape(3, 3)[:, 2]  # the cup's axis, pointing out of the tool
    assert out[2] < -0.99
    adr = model.jnt_qposadr[model.body_jntadr[cube]]
    # Pad face 1.5 mm above the cube's top face (pad half thickness 1.5 mm, cube half 24.9 mm).
    data.qpos[adr : adr + 3] = data.geom_xpos[cup] + out * (0.0015 + 0.0015 + 0.0249)
    mujoco.mj_forward(model, data)
    touching = [c for c in data.contact[: data.ncon] if cup in (c.geom1, c.geom2)]
    assert touching, "the cup sees no contact 1.5 mm above a cube"
    assert all(c.exclude == 1 for c in touching), [c.exclude for c in touching]


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    index = mujoco.mj_name2id(model, kind, name)
    assert index >= 0, f"scene.xml has no {kind.name} named {name!r}"
    return index


def test_scene_names(scene: mujoco.MjModel) -> None:
    body, geom, site = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_SITE
    for owner in "hr":
        for i in range(6):
            name = f"cube_{owner}{i}"
            b = _id(scene, body, name)
            g = _id(scene, geom, name)
            assert scene.geom_bodyid[g] == b
            assert scene.jnt_type[scene.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_FREE
            assert scene.body_mass[b] == pytest.approx(0.1)
            assert scene.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
    for name in ("supply_human", "supply_robot"):
        _id(scene, site, name)
    hand = _id(scene, body, "hand")
    assert scene.body_mocapid[hand] >= 0
    for i in range(6):
        eq = _id(scene, mujoco.mjtObj.mjOBJ_EQUALITY, f"hand_grip_h{i}")
        assert scene.eq_type[eq] == mujoco.mjtEq.mjEQ_WELD
        assert not scene.eq_active0[eq], "the hand's welds must start inactive"
    for name in ("front34", "top"):
        _id(scene, mujoco.mjtObj.mjOBJ_CAMERA, name)


def test_scene_settings(scene: mujoco.MjModel) -> None:
    assert scene.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert scene.vis.global_.offwidth >= 640
    assert scene.vis.global_.offheight >= 480
    # no textures: on llvmpipe the floor's cost a third of each video frame (assets/scene.xml)
    assert scene.ntex == 0


def _collide(model: mujoco.MjModel, g1: int, g2: int) -> bool:
    bits = model.geom_contype[g1] & model.geom_conaffinity[g2]
    return bool(bits | (model.geom_contype[g2] & model.geom_conaffinity[g1]))


def _finger_geoms(model: mujoco.MjModel) -> list[int]:
    """Geoms on the arm's finger bodies (named like the finger joints)."""
    fingers = [_id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in ("finger_left", "finger_right")]
    return [g for g in range(model.ngeom) if model.geom_bodyid[g] in fingers]


def test_cubes_collide_with_cubes_table_and_pads(jaws_scene: mujoco.MjModel) -> None:
    scene = jaws_scene
    geom = mujoco.mjtObj.mjOBJ_GEOM
    cubes = [_id(scene, geom, f"cube_{o}{i}") for o in "hr" for i in range(6)]
    pads = [g for g in _finger_geoms(scene) if "pad" in (mujoco.mj_id2name(scene, geom, g) or "")]
    assert len(pads) == 2, "expected one pad geom (name containing 'pad') on each finger"
    suction = compose(ASSETS / "scene.xml", "suction")
    assert all(_collide(suction, _id(suction, geom, "suction_cup"), _id(suction, geom, c))
               for c in ("cube_h0", "cube_r0"))
    others = [_id(scene, geom, "table"), *pads]
    for a in cubes:
        for b in cubes + others:
            if a != b:
                assert _collide(scene, a, b), (
                    f"{mujoco.mj_id2name(scene, geom, a)} does not collide with "
                    f"{mujoco.mj_id2name(scene, geom, b)}"
                )
    hand_geoms = np.flatnonzero(scene.geom_bodyid == _id(scene, mujoco.mjtObj.mjOBJ_BODY, "hand"))
    assert hand_geoms.size > 0, "the hand body has no geoms"
    assert all(not _collide(scene, h, c) for h in hand_geoms for c in cubes)


def test_rendering_640x480(scene: mujoco.MjModel) -> None:
    """A 640x480 renderer can be made for both cameras (skipped only without an OpenGL
    context: the backend MUJOCO_GL names cannot be loaded or cannot make a context)."""
    from OpenGL.error import Error as OpenGLError  # PyOpenGL: mujoco's EGL/OSMesa bindings

    try:
        context = mujoco.GLContext(640, 480)
    except (ImportError, RuntimeError, OpenGLError) as exc:  # only the context creation
        pytest.skip(f"no offscreen OpenGL context ({os.environ.get('MUJOCO_GL')}): {exc}")
    context.free()
    renderer = mujoco.Renderer(scene, height=480, width=640)  # any failure here is a failure
    data = mujoco.MjData(scene)
    mujoco.mj_forward(scene, data)
    with renderer:
        for camera in ("front34", "top"):
            renderer.update_scene(data, camera=camera)
            image = renderer.render()
            assert image.shape == (480, 640, 3)
            assert image.std() > 5.0, f"camera {camera} sees a blank image"
