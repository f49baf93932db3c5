"""The network's pose encoding: TCP xyz and the orientation relative to a top-down grasp, /pi.

DESIGN.md asks for "xyz, rpy/pi". Raw rpy of a top-down tool is degenerate (roll jumps between
+pi and -pi), so the angles here are the rpy of R_tcp @ diag(1, -1, -1) (zero for a tool
pointing straight down), with the yaw folded by the grasp's symmetry, YAW_PERIOD = pi/2, into
[-pi/4, pi/4): a parallel-jaw grasp of a cube at yaw, yaw + pi/2, yaw + pi ... closes on the same
pair of faces or the other, equally good, pair. Unfolded, the demonstrations' goal yaws are
bimodal (near 0 and -pi/2, whichever the expert chose) and a regression learns their mean, a
diagonal grasp that fails; folded they are unimodal (the block's own yaw). The sampler turns
every proposal back into both choices (learned.sampler).
"""
from __future__ import annotations

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from tamp.world import pose_from_ee_vector

FLIP = np.diag([1.0, -1.0, -1.0])
YAW_PERIOD = 0.5 * np.pi
YAW_LO = -0.25 * np.pi
GRIPPER_MAX = 0.085


def encode_pose(X: np.ndarray) -> np.ndarray:
    """(6,) float32: x, y, z, and roll, pitch, folded yaw (YAW_PERIOD) of the top-down-relative rotation, over pi."""
    R = np.asarray(X)[:3, :3] @ FLIP
    r, p, y = RollPitchYaw(RotationMatrix(R)).vector()
    y = (y - YAW_LO) % YAW_PERIOD + YAW_LO
    return np.array([*np.asarray(X)[:3, 3], r / np.pi, p / np.pi, y / np.pi], np.float32)


def decode_pose(v: np.ndarray) -> np.ndarray:
    """The 4x4 TCP pose of an encoded vector (inverse of encode_pose up to the yaw fold)."""
    v = np.asarray(v, float)
    X = np.eye(4)
    X[:3, :3] = RollPitchYaw(*(v[3:6] * np.pi)).ToRotationMatrix().matrix() @ FLIP
    X[:3, 3] = v[:3]
    return X


def encode_ee(ee_pose: np.ndarray) -> np.ndarray:
    """Encode an Observation's ee_pose (xyz + world rpy) the same way."""
    return encode_pose(pose_from_ee_vector(ee_pose))
