"""Compose a scene with one of the arm's end effectors: the scene (scene.xml, which includes
the arm to its flange) plus an end-effector file attached at the flange site.

MJCF's <include> cannot choose a file, and an included file cannot reach into the arm's
flange body, so the composition is done here with MjSpec: the end effector's body
`gripper_base` (and its defaults, tendons, equalities and actuators) is attached to the site
`flange` with no name prefix, so every name stays as the contracts spell it. The end
effector's own keyframe `home` (its joints and actuator at rest) is copied into the scene's.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import mujoco

from sim.errors import SceneError
from sim.layout import GRIPPERS, Gripper

ASSETS = Path(__file__).resolve().parents[1] / "assets"
SCENE_PATH = ASSETS / "scene.xml"
ARM_PATH = ASSETS / "arm.xml"
FLANGE_SITE = "flange"
GRIPPER_BODY = "gripper_base"
HOME_KEY = "home"
_PREFIX_WARNING = "Attaching a spec with an empty prefix"


def gripper_path(gripper: Gripper) -> Path:
    """The MJCF file of an end effector."""
    if gripper not in GRIPPERS:
        raise SceneError(f"unknown gripper {gripper!r}; choose one of {GRIPPERS}")
    return ASSETS / f"{gripper}.xml"


def compose_spec(path: str | Path, gripper: Gripper) -> mujoco.MjSpec:
    """The spec of a model file (a scene, or arm.xml) with the gripper attached at its flange."""
    tool_file = gripper_path(gripper)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        tool = mujoco.MjSpec.from_file(str(tool_file))
    except ValueError as exc:
        raise SceneError(f"cannot load {path} with {tool_file.name}: {exc}") from exc
    flange = spec.site(FLANGE_SITE)
    if flange is None:
        raise SceneError(f"{path} has no site {FLANGE_SITE!r} to attach the {gripper} to")
    body = tool.body(GRIPPER_BODY)
    if body is None:
        raise SceneError(f"{tool_file} has no body {GRIPPER_BODY!r}")
    for key in list(tool.keys):
        tool.delete(key)  # copied into the scene's keyframe after compiling (see compose)
    with _quiet_prefix_warning():
        flange.attach_body(body, "", "")
    return spec


@contextmanager
def _quiet_prefix_warning() -> Iterator[None]:
    """MjSpec warns (on attaching and on compiling) that an empty prefix may keep a model from
    being saved back to XML; the composed model is never saved, and the contracts want the
    names unprefixed."""
    previous = mujoco.get_mju_user_warning()

    def handler(message: str) -> None:
        if not message.startswith(_PREFIX_WARNING):
            if previous is not None:
                previous(message)
            else:
                warnings.warn(message, stacklevel=2)

    mujoco.set_mju_user_warning(handler)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=_PREFIX_WARNING)
            yield
    finally:
        mujoco.set_mju_user_warning(previous)


def compose(path: str | Path | None = None, gripper: Gripper = "jaws") -> mujoco.MjModel:
    """Compile a scene (default: assets/scene.xml) with the gripper at the arm's flange.

    The scene's keyframe `home` gets the gripper's own `home` values for its joints and its
    actuators (the jaws open, the suction off).
    """
    path = Path(path) if path is not None else SCENE_PATH
    model = compile_spec(compose_spec(path, gripper))
    _copy_home(model, gripper_path(gripper))
    return model


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """Compile a composed spec (quietly about the empty attach prefix, see compose_spec)."""
    try:
        with _quiet_prefix_warning():
            return spec.compile()
    except ValueError as exc:
        raise SceneError(f"cannot compile the composed model: {exc}") from exc


def _copy_home(model: mujoco.MjModel, tool_file: Path) -> None:
    """Write the end effector's keyframe `home` into the composed model's, by name."""
    scene_key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY)
    tool = mujoco.MjModel.from_xml_path(str(tool_file))
    tool_key = mujoco.mj_name2id(tool, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY)
    if scene_key < 0 or tool_key < 0:
        return
    for joint in range(tool.njnt):
        name = mujoco.mj_id2name(tool, mujoco.mjtObj.mjOBJ_JOINT, joint)
        src, dst = int(tool.jnt_qposadr[joint]), int(model.joint(name).qposadr[0])
        width = {0: 7, 1: 4}.get(int(tool.jnt_type[joint]), 1)
        model.key_qpos[scene_key, dst : dst + width] = tool.key_qpos[tool_key, src : src + width]
    for actuator in range(tool.nu):
        name = mujoco.mj_id2name(tool, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator)
        model.key_ctrl[scene_key, model.actuator(name).id] = tool.key_ctrl[tool_key, actuator]


def gripper_of(model: mujoco.MjModel) -> Gripper:
    """Which end effector a composed model carries (by its actuator's name)."""
    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu)}
    if "suction" in names:
        return "suction"
    if "gripper" in names:
        return "jaws"
    raise SceneError("the model carries no known end effector")
