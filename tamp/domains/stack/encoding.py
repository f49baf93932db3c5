"""The stacking domain's tool-pose encoding for the learned model: xyz and the rpy of a top-down tool
over pi, with the grasp's quarter-turn yaw symmetry folded away (and unfolded by `goal_variants`)."""
from __future__ import annotations

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

FLIP = np.diag([1.0, -1.0, -1.0])
YAW_PERIOD = 0.5 * np.pi
YAW_LO = -0.25 * np.pi


def encode_pose(X: np.ndarray) -> np.ndarray:
    """(6,) float32: x, y, z, and roll, pitch, folded yaw of the top-down-relative rotation, over pi.

    Raw rpy of a top-down tool is degenerate (roll jumps between +pi and -pi), so the angles are
    the rpy of R_tcp @ diag(1, -1, -1), with the yaw folded by the grasp's symmetry, YAW_PERIOD =
    pi/2, into [-pi/4, pi/4): a parallel-jaw grasp of a cube at yaw, yaw + pi/2, yaw + pi ... closes
    on one pair of faces or the other, equally good. Unfolded, the demonstrations' goal yaws are
    bimodal (near 0 and -pi/2, whichever the expert chose) and a regression learns their mean, a
    diagonal grasp that fails; folded they are unimodal. `goal_variants` turns a folded goal back
    into both grasps.
    """
    R = np.asarray(X)[:3, :3] @ FLIP
    r, p, y = RollPitchYaw(RotationMatrix(R)).vector()
    y = (y - YAW_LO) % YAW_PERIOD + YAW_LO
    return np.array([*np.asarray(X)[:3, 3], r / np.pi, p / np.pi, y / np.pi], np.float32)


def goal_variants(X: np.ndarray) -> list[np.ndarray]:
    """A folded key goal as both grasps of the cube: as imagined, and turned by -YAW_PERIOD about
    the world z axis through the tool point."""
    c, s = np.cos(-YAW_PERIOD), np.sin(-YAW_PERIOD)
    Y = np.array(X, dtype=float)
    Y[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ Y[:3, :3]
    return [np.array(X, dtype=float), Y]


def _rz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


_SYMMETRY = [_rz(k * YAW_PERIOD) for k in range(int(round(2 * np.pi / YAW_PERIOD)))]


def orientation_error_deg(pred: np.ndarray, true: np.ndarray) -> float:
    """Angle (deg) between the tool rotations of two encoded poses, modulo the grasp's symmetry:
    turns by YAW_PERIOD about the tool axis on either side (the tool frame's flipped jaws, the
    world frame's yaw fold), which grasp the same faces and which the encoding cannot tell apart."""
    Rp = decode_pose(pred)[:3, :3]
    Rt = decode_pose(true)[:3, :3]
    c = [(np.trace(Rp.T @ a @ Rt @ b) - 1.0) / 2.0 for a in _SYMMETRY for b in _SYMMETRY]
    return float(np.degrees(np.arccos(np.clip(max(c), -1.0, 1.0))))


def decode_pose(v: np.ndarray) -> np.ndarray:
    """The 4x4 TCP pose of an encoded vector (inverse of encode_pose up to the yaw fold)."""
    v = np.asarray(v, float)
    X = np.eye(4)
    X[:3, :3] = RollPitchYaw(*(v[3:6] * np.pi)).ToRotationMatrix().matrix() @ FLIP
    X[:3, 3] = v[:3]
    return X
