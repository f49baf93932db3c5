"""The Franka Emika Panda with its hand: the model (tamp/models/panda, from example-robot-data's
`panda_description`, tools/vendor_panda.py), Franka's published joint limits, and analytical IK.

IK is frankik's closed form (He & Liu 2021): four solutions for each value of the seventh joint, which resolves the
arm's redundancy. `tcp_inverse` sweeps that joint over `Q7_SWEEP` and offers every distinct solution within the
limits, nearest `q_near` first, as the UR5's eight are offered. Frames: the TCP is the model's `panda_hand_tcp`
(between the finger pads, the fingers closing along its y axis, its z axis pointing out of the hand, as the UR5
gripper's `tool_tcp`); frankik's `fk` is that frame and its IK takes the flange (`panda_link8`).
"""
from __future__ import annotations

import frankik
import numpy as np

from ..resources import MODELS
from .. import robot
from ..robot import Gripper, RobotDescription

JOINT_NAMES = tuple(f"panda_joint{i}" for i in range(1, 8))
# Franka's published limits (Panda datasheet, "Robot and interface specifications")
JOINT_LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
JOINT_UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
MAX_VELOCITY = np.array([2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100])  # rad/s
PUBLISHED_ACCELERATION = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])  # rad/s^2
MAX_JERK = np.array([7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0])  # rad/s^3
MAX_EFFORT = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])  # N m
# Plans are timed at 3 rad/s^2 on every joint (the UR5's), within the published limits: a block held by friction
# stays in the grasp at that rate, and the physics check's joint tracking keeps up with it.
PLAN_ACCELERATION = np.minimum(robot.PLAN_ACCELERATION, PUBLISHED_ACCELERATION)
HOME = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])  # Franka's ready pose

GRIPPER_MAX = 0.08  # m: the Franka hand's full opening (two fingers of 4 cm stroke)
# Where a problem's blocks may stand: out to 0.805 m from the base's axis, Franka's published reach of 855 mm less
# the 50 mm the UR5's band keeps inside UR's published 850 mm (its closed-form IK reaches a top-down grasp at the
# base's height out to 0.80 m), and from the UR5's inner 0.25 m (no minimum is published). The base's keep-out holds
# panda_link0's collision mesh (tamp/models/panda/meshes/link0.obj: its farthest vertex 0.1546 m from the base's
# axis, its height 0 to 0.140 m).
REACH = (0.25, 0.805)
BASE_RADIUS = 0.155
BASE_Z = (0.0, 0.14)
# flange (panda_link8) -> TCP (panda_hand_tcp): the hand turned -45 deg about z, the TCP 10.34 cm out along z
X_FLANGE_TCP = np.array([[np.cos(-np.pi / 4), -np.sin(-np.pi / 4), 0.0, 0.0],
                         [np.sin(-np.pi / 4), np.cos(-np.pi / 4), 0.0, 0.0],
                         [0.0, 0.0, 1.0, 0.1034],
                         [0.0, 0.0, 0.0, 1.0]])
X_TCP_FLANGE = np.linalg.inv(X_FLANGE_TCP)
Q7_SWEEP = np.linspace(JOINT_LOWER[6], JOINT_UPPER[6], 10)[1:-1]  # the seventh joint's values IK is solved at
DISTINCT = 1e-6  # rad: solutions closer than this are one


def tcp_forward(q: np.ndarray, X_world_base: np.ndarray = np.eye(4)) -> np.ndarray:
    """TCP pose in the world (frankik's closed-form FK, equal to the model's panda_hand_tcp frame), 4x4."""
    return np.asarray(X_world_base) @ frankik.fk(np.asarray(q, float))


def within_limits(q: np.ndarray) -> bool:
    """True when every joint is inside the Panda's position limits."""
    q = np.asarray(q, float)
    return bool(np.all(q >= JOINT_LOWER) and np.all(q <= JOINT_UPPER))


def tcp_inverse(X_world_tcp: np.ndarray, X_world_base: np.ndarray = np.eye(4),
                q_near: np.ndarray | None = None) -> list[np.ndarray]:
    """Every distinct IK solution within the joint limits for a TCP pose, over the seventh joint's sweep
    (`Q7_SWEEP`, and q_near's own seventh joint when given), nearest `q_near` first."""
    X_flange = np.linalg.inv(np.asarray(X_world_base, float)) @ np.asarray(X_world_tcp, float) @ X_TCP_FLANGE
    X_flange = np.ascontiguousarray(X_flange)
    near = HOME if q_near is None else np.asarray(q_near, float)
    q7s = Q7_SWEEP if q_near is None else np.concatenate([[near[6]], Q7_SWEEP])
    found = []
    for q7 in q7s:
        if not JOINT_LOWER[6] <= q7 <= JOINT_UPPER[6]:
            continue
        Q = np.asarray(frankik.ik_full(X_flange, near, float(q7)), float).reshape(-1, 7)
        for q in Q[np.all(np.isfinite(Q), axis=1)]:
            if within_limits(q) and all(np.max(np.abs(q - s)) > DISTINCT for s in found):
                found.append(q)
    if q_near is not None:
        found.sort(key=lambda s: float(np.linalg.norm(s - near)))
    return found


DESCRIPTION = RobotDescription(
    name="Panda", joint_names=JOINT_NAMES, lower=JOINT_LOWER, upper=JOINT_UPPER, max_velocity=MAX_VELOCITY,
    max_acceleration=PLAN_ACCELERATION, max_effort=MAX_EFFORT, max_jerk=MAX_JERK,
    model_file=MODELS / "panda" / "panda.urdf", base_link="panda_link0", tcp_frame="panda_hand_tcp",
    forward=tcp_forward, inverse=tcp_inverse,
    gripper=Gripper(max_opening=GRIPPER_MAX, finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
                    finger_bodies=("panda_leftfinger", "panda_rightfinger"), finger_force=35.0),
    gains=((3000.0, 3000.0, 3000.0, 3000.0, 600.0, 600.0, 300.0), (150.0, 150.0, 150.0, 150.0, 20.0, 20.0, 10.0)),
    home=HOME, ik_solutions=4 * (len(Q7_SWEEP) + 1), reach=REACH, base_radius=BASE_RADIUS, base_z=BASE_Z,
)
