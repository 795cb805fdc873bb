"""The arm's names, its home pose, and where its joints and actuators sit in a model."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import mujoco
import numpy as np

ARM_XML: Path = Path(__file__).resolve().parent.parent / "assets" / "arm.xml"

JOINTS: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 8))
ACTUATORS: tuple[str, ...] = tuple(f"actuator{i}" for i in range(1, 8))
FINGERS: tuple[str, str] = ("finger_left", "finger_right")
GRIPPER: str = "gripper"  # the jaws' actuator (jaws.xml)
SUCTION: str = "suction"  # the vacuum cup's adhesion actuator (suction.xml)
CUP: str = "suction_cup"  # the cup's body and geom
TCP: str = "tcp"

HOME_KEY: str = "home"


def _home_from_keyframe(path: Path = ARM_XML, key: str = HOME_KEY) -> np.ndarray:
    """The arm's joints in the robot file's keyframe (tool down over the workspace, the
    Panda's "ready" pose): the one definition of the home pose."""
    for element in ElementTree.parse(path).getroot().iter("key"):
        if element.get("name") == key:
            q = np.array([float(v) for v in (element.get("qpos") or "").split()][: len(JOINTS)])
            if q.size == len(JOINTS):
                q.setflags(write=False)
                return q
    raise ValueError(f"{path} has no keyframe {key!r} with {len(JOINTS)} arm joints")


HOME_Q: np.ndarray = _home_from_keyframe()

GRIPPER_OPEN: float = 0.04  # each jaw's travel: 8 cm between the pads
GRIPPER_CLOSED: float = 0.0  # commanded while holding; the cube stops the jaws at 0.025
JAW_HOLDING_MIN: float = 0.02  # jaws closer than this hold nothing 5 cm wide
SUCTION_ON: float = 1.0  # adhesion control while holding: the actuator's full gain
SUCTION_OFF: float = 0.0


@dataclass(frozen=True)
class ArmIndex:
    """Addresses of the arm inside one compiled model (the scene or the arm alone)."""

    qpos: np.ndarray  # (7,) qpos addresses of joint1..joint7
    dof: np.ndarray  # (7,) dof addresses
    actuators: np.ndarray  # (7,) actuator ids of actuator1..actuator7
    fingers_qpos: np.ndarray  # (2,) qpos addresses of the finger slides; (0,) for suction
    gripper: int  # actuator id of the end effector (the jaws' or the cup's)
    tcp: int  # site id
    suction: bool = False  # the end effector is the vacuum cup
    cup_geom: int = -1  # the cup's geom id (suction only)

    @classmethod
    def of(cls, model: mujoco.MjModel) -> ArmIndex:
        joint = model.joint
        suction = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, SUCTION) >= 0
        fingers = [] if suction else [joint(n).qposadr[0] for n in FINGERS]
        return cls(
            qpos=np.array([joint(n).qposadr[0] for n in JOINTS]),
            dof=np.array([joint(n).dofadr[0] for n in JOINTS]),
            actuators=np.array([model.actuator(n).id for n in ACTUATORS]),
            fingers_qpos=np.array(fingers, dtype=int),
            gripper=model.actuator(SUCTION if suction else GRIPPER).id,
            tcp=model.site(TCP).id,
            suction=suction,
            cup_geom=model.geom(CUP).id if suction else -1,
        )

    @property
    def released(self) -> float:
        """The end effector's control when it holds nothing (jaws open, suction off)."""
        return SUCTION_OFF if self.suction else GRIPPER_OPEN

    def q(self, data: mujoco.MjData) -> np.ndarray:
        """The arm's joint angles."""
        return data.qpos[self.qpos].copy()

    def jaw(self, data: mujoco.MjData) -> float:
        """Mean jaw travel (0 closed, 0.04 open)."""
        return float(data.qpos[self.fingers_qpos].mean())

    def tcp_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and rotation matrix (3, 3) of the tool site in the world."""
        return data.site_xpos[self.tcp].copy(), data.site_xmat[self.tcp].reshape(3, 3).copy()


def set_home(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Put the arm at HOME_Q with open jaws (or the suction off), at rest, and aim its servos
    there."""
    idx = ArmIndex.of(model)
    data.qpos[idx.qpos] = HOME_Q
    data.qvel[idx.dof] = 0.0
    data.qpos[idx.fingers_qpos] = GRIPPER_OPEN
    data.ctrl[idx.actuators] = HOME_Q
    data.ctrl[idx.gripper] = idx.released
    mujoco.mj_forward(model, data)
