"""Run a navigation plan and check what really happens: every trajectory segment collision-free and
inside the yard, the time limit, and at the end a standoff pose of the goal object."""
from __future__ import annotations

import numpy as np

from ...plan import ExecutionResult, Plan
from ...state import WorldState
from .task import at_object, standoff_error


def execute(world, state: WorldState, plan: Plan, *, time_limit_s: float | None = None) -> ExecutionResult:
    """Execute `plan` from `state`; the result says whether the robot really ends facing the goal object."""
    problem = world.problem
    time_limit_s = problem.episode_time_limit_s if time_limit_s is None else time_limit_s
    frames: list = [(0.0, state)]
    t, s = 0.0, state
    for n, step in enumerate(plan.steps):
        traj = step.trajectory
        if np.abs(traj.q[0][[0, 1]] - s.q[[0, 1]]).max() > 1e-3:
            return ExecutionResult(False, f"{step.label} starts away from where the robot is (a broken plan)",
                                   s, frames, t, n)
        for i, q in enumerate(traj.q):
            if not world.in_bounds(q):
                return ExecutionResult(False, f"left the yard at t={t + traj.t[i]:.2f} s during {step.label}",
                                       s, frames, t, n)
            if i > 0 and not world.edge_collision_free(traj.q[i - 1], q):
                return ExecutionResult(False, f"contact with {', '.join(world.colliders(q)) or 'an obstacle'} at "
                                       f"t={t + traj.t[i]:.2f} s during {step.label}", s, frames, t, n)
            s = s.with_q(q)
            frames.append((t + float(traj.t[i]), s))
        t += traj.duration
        if t > time_limit_s:
            return ExecutionResult(False, f"time out: {t:.1f} s > {time_limit_s:.0f} s", s, frames, t, n)
    goal = problem.goal.investigate
    if at_object(problem, s.q) != goal:
        d, f = standoff_error(problem, goal, s.q)
        return ExecutionResult(False, f"plan executed but the robot is not at a standoff pose of {goal} "
                               f"(distance off by {d:+.2f} m, facing off by {np.degrees(f):.0f} deg)",
                               s, frames, t, len(plan.steps))
    return ExecutionResult(True, "", s, frames, t, len(plan.steps))
