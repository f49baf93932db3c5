"""Run a plan in the world and check what really happens: collisions along every trajectory,
joint limits, grasps and releases by the contact rules, block heights, time, and the goal."""
from __future__ import annotations

import numpy as np

from ...plan import ExecutionResult, Plan, PlanStep
from ...robots import ur5 as kinematics
from ...state import WorldState
from . import contact as physics
from .options import MAX_BLOCK_Z, goal_reached
CLEARANCE = 0.03  # m: at the end the TCP must be this far above every block top


def _collider(world, q, state) -> str:
    """Names of what the robot touches at q (for the failure message)."""
    world.sync_held(state)
    clearance = world.checker.CalcRobotClearance(world.positions(q, state), 0.0)
    names = set()
    for other, d in zip(clearance.other_indices(), clearance.distances()):
        if d < 0:
            names.add(world.plant.get_body(other).name())
    return ", ".join(sorted(names)) or "itself"


def follow(world, step: PlanStep, state: WorldState, t0: float, frames: list) -> tuple[bool, str, WorldState]:
    """Move along one step's trajectory, checking every segment; returns (ok, reason, end state)."""
    traj = step.trajectory
    s = state
    for i, q in enumerate(traj.q):
        if not kinematics.within_limits(q):
            return False, f"joint limit at t={t0 + traj.t[i]:.2f} s during {step.label}", s
        if i > 0 and not world.edge_collision_free(traj.q[i - 1], q, s):
            return False, (f"contact with {_collider(world, q, s)} at t={t0 + traj.t[i]:.2f} s "
                           f"during {step.label}"), s
        s = s.with_q(q)
        if s.held is not None and world.block_pose(s, s.held)[2, 3] > MAX_BLOCK_Z:
            return False, f"{s.held} carried above {MAX_BLOCK_Z} m during {step.label}", s
        frames.append((t0 + float(traj.t[i]), s))
    return True, "", s


def execute(world, state: WorldState, plan: Plan, *, time_limit_s: float | None = None) -> ExecutionResult:
    """Execute `plan` from `state`; the result says whether the goal was really reached.

    (Execution noise for demonstrations lives in the expert, expert.py.)"""
    time_limit_s = world.problem.episode_time_limit_s if time_limit_s is None else time_limit_s
    frames: list = [(0.0, state)]
    t = 0.0
    s = state
    for n, step in enumerate(plan.steps):
        sub = step.label.split(":")[1]
        if sub in ("close_gripper", "open_gripper"):
            out = physics.grasp(world, s, step.action.block) if sub == "close_gripper" else physics.release(world, s)
            if not out.ok:
                return ExecutionResult(False, f"{step.label}: {out.reason}", s, frames, t, n)
            s = out.state
            t += step.trajectory.duration
            frames.append((t, s))
            continue
        if np.abs(step.trajectory.q[0] - s.q).max() > 1e-3:
            return ExecutionResult(False, f"{step.label} starts away from where the arm is (a broken plan)",
                                   s, frames, t, n)
        ok, reason, s = follow(world, step, s, t, frames)
        t += step.trajectory.duration
        if not ok:
            return ExecutionResult(False, reason, s, frames, t, n)
        if t > time_limit_s:
            return ExecutionResult(False, f"time out: {t:.1f} s > {time_limit_s:.0f} s", s, frames, t, n)
    sym = physics.symbolic_state(world, s)
    if not goal_reached(sym, world.problem.goal):
        return ExecutionResult(False, "plan executed but the goal does not hold", s, frames, t, len(plan.steps))
    tops = [world.block_pose(s, b)[2, 3] + world.problem.block(b).size / 2 for b in world.problem.block_names]
    if world.fk(s.q)[2, 3] < max(tops) + CLEARANCE:
        return ExecutionResult(False, "goal holds but the arm is not back clear of the blocks", s, frames, t,
                               len(plan.steps))
    return ExecutionResult(True, "", s, frames, t, len(plan.steps))
