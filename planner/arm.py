"""The arm's names, its home pose, and where its joints and actuators sit in a model."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

ARM_XML: Path = Path(__file__).resolve().parent.parent / "assets" / "arm.xml"

JOINTS: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 8))
ACTUATORS: tuple[str, ...] = tuple(f"actuator{i}" for i in range(1, 8))
FINGERS: tuple[str, str] = ("finger_left", "finger_right")
GRIPPER: str = "gripper"
TCP: str = "tcp"

# Tool pointing down over the workspace, wrist near the middle of its ranges (the Panda's
# "ready" pose); the same values as arm.xml's keyframe "home".
HOME_Q: np.ndarray = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
HOME_Q.setflags(write=False)

GRIPPER_OPEN: float = 0.04  # each jaw's travel: 8 cm between the pads
GRIPPER_CLOSED: float = 0.0  # commanded while holding; the cube stops the jaws at 0.025
JAW_HOLDING_MIN: float = 0.02  # jaws closer than this hold nothing 5 cm wide


@dataclass(frozen=True)
class ArmIndex:
    """Addresses of the arm inside one compiled model (the scene or the arm alone)."""

    qpos: np.ndarray  # (7,) qpos addresses of joint1..joint7
    dof: np.ndarray  # (7,) dof addresses
    actuators: np.ndarray  # (7,) actuator ids of actuator1..actuator7
    fingers_qpos: np.ndarray  # (2,) qpos addresses of the finger slides
    gripper: int  # actuator id
    tcp: int  # site id
    hand_body: int

    @classmethod
    def of(cls, model: mujoco.MjModel) -> ArmIndex:
        joint = model.joint
        return cls(
            qpos=np.array([joint(n).qposadr[0] for n in JOINTS]),
            dof=np.array([joint(n).dofadr[0] for n in JOINTS]),
            actuators=np.array([model.actuator(n).id for n in ACTUATORS]),
            fingers_qpos=np.array([joint(n).qposadr[0] for n in FINGERS]),
            gripper=model.actuator(GRIPPER).id,
            tcp=model.site(TCP).id,
            hand_body=model.body("gripper_base").id,
        )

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
    """Put the arm at HOME_Q with open jaws, at rest, and aim its servos there."""
    idx = ArmIndex.of(model)
    data.qpos[idx.qpos] = HOME_Q
    data.qvel[idx.dof] = 0.0
    data.qpos[idx.fingers_qpos] = GRIPPER_OPEN
    data.ctrl[idx.actuators] = HOME_Q
    data.ctrl[idx.gripper] = GRIPPER_OPEN
    mujoco.mj_forward(model, data)
