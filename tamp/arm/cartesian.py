"""Straight tool-line moves: `cartesian_path` follows a line of the TCP (orientation slerped) in IK."""
from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
from pydrake.math import RotationMatrix

from .certify import certify_edge
from ..motion.core import CartesianPathError, JointPath, StartInCollision, path_length

if TYPE_CHECKING:
    from ..state import WorldState
    from .world import ArmWorld

MAX_JOINT_STEP = 0.2  # rad per 5 mm of tool travel: more is an IK branch jump
ROT_STEP_PER_M = 10.0  # rad of tool rotation that counts like 1 m of travel (0.05 rad ~ 5 mm)


def cartesian_path(world: "ArmWorld", start_q: np.ndarray, X_target: np.ndarray, state: "WorldState",
                   step: float = 0.005, *, max_joint_step: float = MAX_JOINT_STEP, certify: bool = True) -> JointPath:
    """Joint path moving the TCP on the straight line fk(start_q) -> X_target (slerped rotation).

    Each sample takes the IK branch nearest the previous configuration; a joint jump above
    `max_joint_step` per 5 mm, a missing IK solution or a colliding edge raises CartesianPathError.
    """
    t0 = time.perf_counter()
    q = np.asarray(start_q, float).reshape(-1)
    X0, X1 = world.fk(q), np.asarray(X_target, float)
    if not world.collision_free(q, state):
        raise StartInCollision(f"start in collision: q={np.round(q, 3).tolist()}")
    p0, p1 = X0[:3, 3], X1[:3, 3]
    r0 = RotationMatrix(X0[:3, :3].copy()).ToQuaternion()
    r1 = RotationMatrix(X1[:3, :3].copy()).ToQuaternion()
    dist = float(np.linalg.norm(p1 - p0))
    angle = float(RotationMatrix(X0[:3, :3].T @ X1[:3, :3]).ToAngleAxis().angle())
    n = max(1, int(np.ceil(max(dist, angle / ROT_STEP_PER_M) / step)))
    limit = max_joint_step * max(1.0, (max(dist, angle / ROT_STEP_PER_M) / n) / 0.005)
    out, edges, states = [q], 0, 1
    for k in range(1, n + 1):
        s = k / n
        X = np.eye(4)
        X[:3, :3] = RotationMatrix(r0.slerp(s, r1)).matrix()
        X[:3, 3] = p0 + s * (p1 - p0)
        if k == n:
            X = X1
        sols = world.ik(X, q_near=q)
        where = f"{100 * s:.0f}% ({s * dist * 100:.1f} of {dist * 100:.1f} cm) along the tool line"
        if not sols:
            raise CartesianPathError(f"cartesian path: no IK solution {where}", kind="straight_line_ik")
        nxt = min(sols, key=lambda c: float(np.max(np.abs(c - q))))
        jump = float(np.max(np.abs(nxt - q)))
        if jump > limit:
            j = int(np.argmax(np.abs(nxt - q)))
            raise CartesianPathError(f"cartesian path: IK branch jump of {jump:.2f} rad at joint {j} {where}",
                                     kind="straight_line_jump")
        edges += 1
        states += 1
        if not world.edge_collision_free(q, nxt, state):
            raise CartesianPathError(f"cartesian path: collision {where}", kind="straight_line_collision")
        out.append(nxt)
        q = nxt
    w = np.array(out)
    certified, t_cert = False, 0.0
    if certify:
        tc = time.perf_counter()
        for i, (a, b) in enumerate(zip(w[:-1], w[1:])):
            if not certify_edge(world, a, b, state):
                s = (i + 1) / n
                raise CartesianPathError(f"cartesian path: contact found by certification {100 * s:.0f}% "
                                         f"({s * dist * 100:.1f} of {dist * 100:.1f} cm) along the tool line",
                                         kind="straight_line_collision")
        certified, t_cert = True, time.perf_counter() - tc
    L = path_length(w)
    return JointPath(w, "cartesian", time.perf_counter() - t0, edges, states, L, L, certified, t_cert)
