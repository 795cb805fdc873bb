"""Body poses from joint positions, for many samples at once (MuJoCo's forward kinematics).

The recorder samples `qpos` and the mocap poses, a copy the physics loop can make without
Python at every sample (`sim.world.Samples`); the writer process turns them into the poses
it records. For every body, parents before children (MuJoCo numbers them so):

- a mocap body's pose is its mocap pose;
- any other body starts at its parent's pose composed with its own (`body_pos`, `body_quat`);
- each of its joints then moves it: a free joint sets the pose to its 7 coordinates; a hinge
  rotates by `qpos - qpos0` about its axis through its anchor, a ball by its quaternion about
  its anchor; a slide moves by `qpos - qpos0` along its axis.

Quaternions are (w, x, y, z), normalised where MuJoCo normalises them, and multiplied in
MuJoCo's order, so their signs are MuJoCo's too. Each product with a fixed quaternion is one
matrix product over all samples (`right_product`), each rotation of a fixed vector one
quadratic form (`rotation_forms`): a numpy call costs the same for 1 sample or 240.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

FREE, BALL, SLIDE, HINGE = 0, 1, 2, 3
"""MuJoCo's joint types (`mjtJoint`), as `jnt_type` holds them."""

KINEMATIC_ARRAYS = (
    "body_parentid", "body_mocapid", "body_pos", "body_quat", "body_jntadr", "body_jntnum",
    "jnt_type", "jnt_qposadr", "jnt_pos", "jnt_axis", "qpos0",
)
"""The model arrays the kinematics reads (under MuJoCo's names)."""

_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def sample_width(nq: int, nmocap: int) -> int:
    """The numbers in a pose sample: qpos, then the mocap positions and quaternions (the
    layout of `mj_getState` with QPOS | MOCAP_POS | MOCAP_QUAT)."""
    return nq + 7 * nmocap


def right_product(b: np.ndarray) -> np.ndarray:
    """The 4x4 matrix M with q @ M = q b (Hamilton product) for (w, x, y, z) row vectors."""
    w, x, y, z = b
    return np.array([[w, x, y, z],
                     [-x, w, -z, y],
                     [-y, z, w, -x],
                     [-z, -y, x, w]])


def rotation_forms(v: np.ndarray) -> np.ndarray:
    """(3, 4, 4) symmetric matrices A with (q A_i q) = (q v q*)_i for unit quaternions q."""
    forms = np.zeros((3, 4, 4))
    # q v q* = v (w^2 - u.u) + 2 u (u.v) + 2 w (u x v); each term a product of two of q's
    # coordinates, split evenly over the two symmetric entries
    basis = np.eye(3)
    for i in range(3):
        e = basis[i]
        a = forms[i]
        a[0, 0] += v[i]
        for j in range(3):
            a[1 + j, 1 + j] -= v[i]
            a[1 + i, 1 + j] += v[j]
            a[1 + j, 1 + i] += v[j]
        cross = np.cross(np.eye(3), v) @ e  # (u x v)_i = sum_j u_j (e_j x v)_i
        for j in range(3):
            a[0, 1 + j] += cross[j]
            a[1 + j, 0] += cross[j]
    return forms


def rotate(q: np.ndarray, forms: np.ndarray) -> np.ndarray:
    """A fixed vector rotated by (n, 4) unit quaternions; `forms` are its `rotation_forms`
    laid out (4, 12) (`stacked_forms`): one matrix product and one row-wise contraction."""
    return np.einsum("nkj,nj->nk", (q @ forms).reshape(-1, 3, 4), q)


def stacked_forms(forms: np.ndarray) -> np.ndarray:
    """(3, 4, 4) rotation forms as the (4, 12) matrix `rotate` multiplies by."""
    return np.ascontiguousarray(forms.transpose(1, 0, 2).reshape(4, 12))


def normalized(q: np.ndarray) -> np.ndarray:
    """Quaternions scaled to unit length (a zero one becomes the identity, as in MuJoCo)."""
    norm = np.sqrt(np.einsum("...i,...i->...", q, q))[..., None]
    small = norm < 1e-14
    if small.any():
        return np.where(small, _IDENTITY, q / np.where(small, 1.0, norm))
    return q / norm


@dataclass(frozen=True)
class _Joint:
    kind: int
    adr: int
    zero: float  # qpos0 of a hinge or slide
    axis: np.ndarray
    axis_product: np.ndarray  # right_product of (0, axis): hinges
    axis_forms: np.ndarray  # slides (`stacked_forms` forms, as the next)
    anchor_forms: np.ndarray | None  # None: the anchor is the body's origin


@dataclass(frozen=True)
class _Body:
    index: int
    parent: int
    mocap: int
    offset_forms: np.ndarray | None  # body_pos's; None: zero
    turn: np.ndarray | None  # right_product of body_quat; None: identity
    joints: tuple[_Joint, ...]


class Kinematics:
    """A model's kinematic tree, made ready for `body_poses` (built once per model).

    `model`: anything with `KINEMATIC_ARRAYS` and `nbody` (a `mujoco.MjModel`, or a
    recording's `SceneModel`)."""

    def __init__(self, model: Any) -> None:
        self.nbody = int(model.nbody)
        self.nq = len(model.qpos0)
        self.nmocap = int(np.max(model.body_mocapid, initial=-1)) + 1
        bodies, free = [], []
        for b in range(1, self.nbody):
            start, count = int(model.body_jntadr[b]), int(model.body_jntnum[b])
            types = [int(model.jnt_type[j]) for j in range(start, start + count)]
            if types == [FREE]:  # the whole pose is in qpos: every such body at once
                free.append((b, int(model.jnt_qposadr[start])))
                continue
            joints = tuple(self._joint(model, j) for j in range(start, start + count))
            pos, quat = np.asarray(model.body_pos[b]), np.asarray(model.body_quat[b])
            bodies.append(_Body(
                b, int(model.body_parentid[b]), int(model.body_mocapid[b]),
                stacked_forms(rotation_forms(pos)) if np.any(pos) else None,
                right_product(quat) if not np.array_equal(quat, _IDENTITY) else None, joints))
        self._bodies = tuple(bodies)
        self._free = np.array([b for b, _ in free], dtype=np.intp)
        self._free_adr = np.array([adr for _, adr in free], dtype=np.intp)

    @staticmethod
    def _joint(model: Any, j: int) -> _Joint:
        axis, anchor = np.asarray(model.jnt_axis[j], float), np.asarray(model.jnt_pos[j], float)
        adr = int(model.jnt_qposadr[j])
        return _Joint(int(model.jnt_type[j]), adr, float(model.qpos0[adr]), axis,
                      right_product(np.concatenate([[0.0], axis])),
                      stacked_forms(rotation_forms(axis)),
                      stacked_forms(rotation_forms(anchor)) if np.any(anchor) else None)

    def body_poses(self, qpos: np.ndarray, mocap_pos: np.ndarray, mocap_quat: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """World positions (n, nbody, 3) and quaternions (n, nbody, 4) of every body in n
        samples of `qpos` (n, nq) and mocap poses (n, nmocap, 3 | 4)."""
        qpos = np.asarray(qpos, dtype=np.float64)
        n = len(qpos)
        pos = np.zeros((n, self.nbody, 3))
        quat = np.zeros((n, self.nbody, 4))
        quat[:, 0, 0] = 1.0
        if self._free.size:
            at = self._free_adr[:, None]
            pos[:, self._free] = qpos[:, at + np.arange(3)]
            quat[:, self._free] = normalized(qpos[:, at + np.arange(3, 7)])
        for body in self._bodies:
            if body.mocap >= 0:
                p = np.asarray(mocap_pos[:, body.mocap], dtype=np.float64)
                q = normalized(np.asarray(mocap_quat[:, body.mocap], dtype=np.float64))
            else:
                p, q = pos[:, body.parent], quat[:, body.parent]
                if body.offset_forms is not None:
                    p = p + rotate(q, body.offset_forms)
                if body.turn is not None:
                    q = q @ body.turn
            for joint in body.joints:
                p, q = _move(joint, p, q, qpos)
            pos[:, body.index] = p
            quat[:, body.index] = normalized(q)
        return pos, quat


    def sample_poses(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`body_poses` of pose samples, rows of `sample_width` numbers."""
        nq, nmocap = self.nq, self.nmocap
        width = sample_width(nq, nmocap)
        if rows.ndim != 2 or rows.shape[1] != width:
            raise ValueError(f"samples of this scene are rows of {width} numbers "
                             f"(qpos, mocap poses), got an array of shape {rows.shape}")
        quat_at = nq + 3 * nmocap
        return self.body_poses(rows[:, :nq], rows[:, nq:quat_at].reshape(len(rows), nmocap, 3),
                               rows[:, quat_at:].reshape(len(rows), nmocap, 4))


def _move(joint: _Joint, p: np.ndarray, q: np.ndarray, qpos: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray]:
    """A body's pose (p, q) moved by one of its joints."""
    adr = joint.adr
    if joint.kind == FREE:
        return qpos[:, adr : adr + 3], normalized(qpos[:, adr + 3 : adr + 7])
    if joint.kind == SLIDE:
        return p + rotate(q, joint.axis_forms) * (qpos[:, adr] - joint.zero)[:, None], q
    anchor = p if joint.anchor_forms is None else p + rotate(q, joint.anchor_forms)
    if joint.kind == HINGE:
        half = 0.5 * (qpos[:, adr] - joint.zero)
        q = np.cos(half)[:, None] * q + np.sin(half)[:, None] * (q @ joint.axis_product)
    else:  # BALL
        q = _ball(q, normalized(qpos[:, adr : adr + 4]))
    if joint.anchor_forms is None:
        return anchor, q
    return anchor - rotate(q, joint.anchor_forms), q  # q: unit to rounding


def _ball(q: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Row-wise Hamilton products q local of (n, 4) quaternions."""
    w1, x1, y1, z1 = q.T
    w2, x2, y2, z2 = local.T
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=1)
