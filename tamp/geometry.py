"""Pose helpers shared by every domain: 4x4 homogeneous poses from and to (xyz, roll, pitch, yaw)."""
from __future__ import annotations

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix


def pose_matrix(position, yaw: float = 0.0) -> np.ndarray:
    """4x4 pose from a position and a yaw about world z."""
    X = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    X[:2, :2] = [[c, -s], [s, c]]
    X[:3, 3] = position
    return X


def ee_pose_vector(X: np.ndarray) -> np.ndarray:
    """(6,) xyz + roll, pitch, yaw of a 4x4 pose."""
    rpy = RollPitchYaw(RotationMatrix(X[:3, :3].copy())).vector()
    return np.concatenate([X[:3, 3], rpy])


def pose_from_ee_vector(v) -> np.ndarray:
    """4x4 pose of an (6,) xyz + roll, pitch, yaw vector (the inverse of ee_pose_vector)."""
    v = np.asarray(v, float)
    X = np.eye(4)
    X[:3, :3] = RollPitchYaw(*v[3:6]).ToRotationMatrix().matrix()
    X[:3, 3] = v[:3]
    return X
