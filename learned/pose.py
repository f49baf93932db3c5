"""The network's robot-pose encoding, chosen by domain (each domain defines its own in tamp.domains).

The stacking domain's encoding (DESIGN.md's "xyz, rpy/pi", relative to a top-down tool, yaw folded
by the cube grasp's quarter-turn, see tamp.domains.stack) keeps its names here: `encode_pose`,
`decode_pose`, `encode_ee`, `FLIP`, `YAW_LO`, `YAW_PERIOD`, `GRIPPER_MAX`. `encoding_for(domain)` gives any domain's (encode_ee, decode_pose, gripper_max).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from tamp.domains import get_domain
from tamp.domains.stack import FLIP, GRIPPER_MAX, YAW_LO, YAW_PERIOD, decode_pose, encode_pose  # noqa: F401
from tamp.world import pose_from_ee_vector


def encode_ee(ee_pose: np.ndarray) -> np.ndarray:
    """Encode an Observation's ee_pose (xyz + world rpy) the stacking way."""
    return encode_pose(pose_from_ee_vector(ee_pose))


def encoding_for(domain: str = "stack") -> tuple[Callable, Callable, float]:
    """(encode_ee, decode_pose, gripper_max) of a domain: observation pose vector -> (6,) float32,
    (6,) -> 4x4 pose, and the gripper opening that encodes as 1."""
    hooks = get_domain(domain).learned
    enc = hooks.encode_pose
    return (lambda ee_pose: enc(pose_from_ee_vector(ee_pose))), hooks.decode_pose, hooks.gripper_max
