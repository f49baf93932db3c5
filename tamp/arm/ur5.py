"""UR5 kinematics: the DH model, and closed-form IK through `ur-analytic-ik`, in our model's frames.

Our URDF's `base_link` is the DH base frame turned by pi about z, and `tool0` is the DH flange
(the classic ros-industrial convention). The tool centre point (TCP) sits `TCP_OFFSET` metres
along tool0's z axis, between the gripper's finger pads.
"""
from __future__ import annotations

import numpy as np
import ur_analytic_ik

from ..resources import MODELS
from ..robot import PLAN_ACCELERATION, Gripper, RobotDescription

# UR5 (CB3) Denavit-Hartenberg parameters.
DH_D = (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823)
DH_A = (0.0, -0.425, -0.39225, 0.0, 0.0, 0.0)
DH_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)

JOINT_NAMES = (
    "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
    "wrist_1_joint", "wrist_2_joint", "wrist_3_joint",
)
JOINT_LOWER = np.array([-2 * np.pi, -2 * np.pi, -np.pi, -2 * np.pi, -2 * np.pi, -2 * np.pi])
JOINT_UPPER = -JOINT_LOWER
MAX_JOINT_SPEED = np.deg2rad(180.0)  # rad/s, every joint of the UR5

GRIPPER_MAX = 0.085  # m, full opening of the parallel-jaw gripper mounted on tool0
TCP_OFFSET = 0.11  # m from tool0 to the TCP along tool0's z (see tamp/models/ur5_gripper.urdf)

# base_link <- DH base: a half turn about z.
X_BASELINK_DH = np.diag([-1.0, -1.0, 1.0, 1.0])
X_TOOL0_TCP = np.eye(4)
X_TOOL0_TCP[2, 3] = TCP_OFFSET
X_TCP_TOOL0 = np.linalg.inv(X_TOOL0_TCP)


def dh_forward(q: np.ndarray) -> np.ndarray:
    """Flange pose in the DH base frame by the standard DH product (independent of our URDF)."""
    X = np.eye(4)
    for theta, d, a, alpha in zip(q, DH_D, DH_A, DH_ALPHA):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        X = X @ np.array([
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ])
    return X


def tcp_forward(q: np.ndarray, X_world_base: np.ndarray = np.eye(4)) -> np.ndarray:
    """TCP pose in the world from the closed-form UR5 FK (no Drake), 4x4."""
    flange = np.asarray(ur_analytic_ik.ur5.forward_kinematics(*map(float, q)))
    return X_world_base @ X_BASELINK_DH @ flange @ X_TOOL0_TCP


def within_limits(q: np.ndarray) -> bool:
    """True when every joint is inside the UR5's limits (+-2 pi, elbow +-pi)."""
    q = np.asarray(q)
    return bool(np.all(q >= JOINT_LOWER) and np.all(q <= JOINT_UPPER))


def tcp_inverse(
    X_world_tcp: np.ndarray,
    X_world_base: np.ndarray = np.eye(4),
    q_near: np.ndarray | None = None,
    all_aliases: bool = False,
) -> list[np.ndarray]:
    """Closed-form IK solutions (up to 8) for a TCP pose, inside the joint limits.

    ur-analytic-ik returns solutions in (-pi, pi]. Joints with a +-2 pi range reach the same
    pose at q +- 2 pi too: with `q_near`, each solution is moved to its alias nearest `q_near`
    (what a motion planner wants); with `all_aliases`, every alias within limits is returned.
    """
    X_dh_flange = (
        np.linalg.inv(X_BASELINK_DH) @ np.linalg.inv(X_world_base) @ np.asarray(X_world_tcp, float) @ X_TCP_TOOL0
    )
    sols = ur_analytic_ik.ur5.inverse_kinematics(np.ascontiguousarray(X_dh_flange))
    if not sols:
        return []
    Q = np.array(sols, float).reshape(-1, 6)
    Q = Q[np.all(np.isfinite(Q), axis=1)]
    if all_aliases:
        Q = np.concatenate([np.array(_aliases(q)) for q in Q]) if len(Q) else Q
    elif q_near is not None:
        Q = _nearest_alias(Q, np.asarray(q_near, float))
    Q = Q[np.all((Q >= JOINT_LOWER) & (Q <= JOINT_UPPER), axis=1)]
    if len(Q) > 1:  # drop duplicates (singular poses give repeated solutions)
        _, keep = np.unique(np.round(Q, 9), axis=0, return_index=True)
        Q = Q[np.sort(keep)]
    return list(Q)


def _nearest_alias(q: np.ndarray, q_near: np.ndarray) -> np.ndarray:
    """q (..., 6) moved by whole turns, joint by joint, as close to q_near as the limits allow."""
    turns = np.round((q_near - q) / (2 * np.pi))
    c = q + 2 * np.pi * turns
    c = np.where(c > JOINT_UPPER, c - 2 * np.pi, c)
    return np.where(c < JOINT_LOWER, c + 2 * np.pi, c)


def _aliases(q: np.ndarray) -> list[np.ndarray]:
    """Every configuration equal to q modulo 2 pi per joint that lies within the joint limits."""
    options = []
    for j, v in enumerate(q):
        cands = [v + k * 2 * np.pi for k in (-1, 0, 1)]
        options.append([c for c in cands if JOINT_LOWER[j] <= c <= JOINT_UPPER[j]])
    grids = np.meshgrid(*options, indexing="ij")
    return [np.array(v) for v in np.stack([g.ravel() for g in grids], axis=1)]


def closest_ik(X_world_tcp: np.ndarray, q_near: np.ndarray, X_world_base: np.ndarray = np.eye(4)) -> np.ndarray | None:
    """The IK solution (within limits) closest to `q_near` in joint space, or None."""
    sols = tcp_inverse(X_world_tcp, X_world_base, q_near=q_near)
    if not sols:
        return None
    return min(sols, key=lambda s: float(np.linalg.norm(s - q_near)))


# The UR5 (CB3) datasheet: +-360 deg every joint (the elbow +-180 deg in this project), 180 deg/s; the acceleration
# limit is the one plans are time-parameterized with; effort is the URDF's (150 N m shoulder and elbow, 28 N m
# wrists). The gains are the physics check's joint PD tracking (tamp/domains/stack/sim_build.py).
MAX_ACCELERATION = PLAN_ACCELERATION  # rad/s^2, every joint (tamp.robot)
# Where a problem's blocks may stand: 0.25-0.80 m from the base's axis (0.80 m is 50 mm inside UR's published reach
# of 850 mm); the base link's keep-out is its collision cylinder in tamp/models/ur5_gripper.urdf (radius 0.075 m,
# length 0.08 m, centred 0.045 m above the link frame).
REACH = (0.25, 0.80)
BASE_RADIUS = 0.075
BASE_Z = (0.005, 0.085)
DESCRIPTION = RobotDescription(
    name="UR5", joint_names=JOINT_NAMES, lower=JOINT_LOWER, upper=JOINT_UPPER,
    max_velocity=np.full(6, MAX_JOINT_SPEED), max_acceleration=np.full(6, MAX_ACCELERATION),
    max_effort=(150.0, 150.0, 150.0, 28.0, 28.0, 28.0),
    model_file=MODELS / "ur5_gripper.urdf", base_link="base_link", tcp_frame="tool_tcp",
    forward=tcp_forward, inverse=tcp_inverse,
    gripper=Gripper(max_opening=GRIPPER_MAX, finger_joints=("left_finger_joint", "right_finger_joint"),
                    finger_bodies=("left_finger", "right_finger"), finger_force=20.0),
    gains=((6000.0, 6000.0, 3000.0, 600.0, 600.0, 300.0), (300.0, 300.0, 150.0, 20.0, 20.0, 10.0)),
    home=(0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0),  # upright: the TCP 1 m up, clear of a table and its stacks
    ik_solutions=8, reach=REACH, base_radius=BASE_RADIUS, base_z=BASE_Z,
)
