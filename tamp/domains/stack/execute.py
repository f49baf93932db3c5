"""Run a plan in the world and check what really happens: collisions along every trajectory,
joint limits, grasps and releases by the contact rules, block heights, time, and the goal."""
from __future__ import annotations

import numpy as np

from ...plan import ExecutionResult, Plan, PlanStep
from ...geometry import pose_matrix
from ...state import WorldState
from . import contact as physics
from . import facts
from .options import carry_limit, goal_reached
CLEARANCE = 0.03  # m: at the end the TCP must be this far above the top of every block under the open gripper
GRIPPER_REACH_XY = 0.085 / 2 + 0.0175  # m (6 cm): how far from the TCP (in xy) the open gripper
# spans: half its full opening, a 1.2 cm pad and 5 mm
HELD_OBSTACLE_GAP = 0.001  # m: the full-size held block must keep this far from every obstacle (in a transfer, from
# every other block too). The collision checker's held box is HELD_MARGIN (2 mm) smaller per face so that a
# block resting in the grasp is no collision; that let a transfer graze an obstacle, which Drake's simulator
# (sim.py) rejected (11 N, held-out world 100014), so execution checks the true box too.


def clear_of_blocks(X_tcp: np.ndarray, poses: dict, problem) -> bool:
    """Whether the TCP stands CLEARANCE above the top of every block the open gripper could span (within
    GRIPPER_REACH_XY of it in xy, plus the block's half diagonal): the arm ends back clear of what it worked on.
    A tower elsewhere may stand higher."""
    for b in problem.blocks:
        P = np.asarray(poses[b.name])
        near = np.hypot(*(P[:2, 3] - X_tcp[:2, 3])) <= GRIPPER_REACH_XY + np.hypot(*b.dims[:2]) / 2
        if near and X_tcp[2, 3] < P[2, 3] + b.height / 2 + CLEARANCE:
            return False
    return True


def boxes_overlap(A: np.ndarray, half_a, B: np.ndarray, half_b, gap: float = 0.0) -> bool:
    """Whether two oriented boxes (poses A, B; half sizes) come within `gap` (separating axis test)."""
    return bool(boxes_overlap_many(np.asarray(A, float)[None], half_a, B, half_b, gap)[0])


def boxes_overlap_many(A: np.ndarray, half_a, B: np.ndarray, half_b, gap: float = 0.0) -> np.ndarray:
    """`boxes_overlap` of N boxes of one size at poses A (N, 4, 4) with one box B: (N,) bool, the 15 separating
    axes of each pair tested at once."""
    ha, hb = np.asarray(half_a, float), np.asarray(half_b, float) + gap
    d = B[:3, 3] - A[:, :3, 3]                                                      # (N, 3)
    near = np.einsum("ni,ni->n", d, d) <= (np.linalg.norm(ha) + np.linalg.norm(hb)) ** 2  # bounding spheres meet
    out = np.zeros(len(A), bool)
    if not near.any():
        return out
    Ra, Rb, d = A[near, :3, :3], np.broadcast_to(B[:3, :3], (int(near.sum()), 3, 3)), d[near]
    cross = np.cross(Ra[:, :, :, None], Rb[:, :, None, :], axis=1).reshape(len(Ra), 3, 9)  # a_i x b_j
    axes = np.concatenate([Ra, Rb, cross], axis=2)                                  # (M, 3, 15) columns
    norm = np.linalg.norm(axes, axis=1)                                             # (M, 15)
    n = axes / np.where(norm > 1e-9, norm, 1.0)[:, None, :]
    ra = np.einsum("k,mkj->mj", ha, np.abs(np.einsum("mik,mij->mkj", Ra, n)))      # A's half extent along each axis
    rb = np.einsum("k,mkj->mj", hb, np.abs(np.einsum("mik,mij->mkj", Rb, n)))
    separated = (np.abs(np.einsum("mi,mij->mj", d, n)) > ra + rb) & (norm > 1e-9)
    out[near] = ~separated.any(axis=1)
    return out


def _around_held(world, state: WorldState, blocks: bool):
    """(name, pose, half size) of what a held block must keep clear of: every obstacle, and with `blocks` every
    other block."""
    for o in world.problem.obstacles:
        yield o.name, pose_matrix(o.position, o.yaw), np.asarray(o.size) / 2
    if blocks:
        for name in world.problem.block_names:
            if name != state.held:
                yield name, world.block_pose(state, name), np.asarray(world.problem.block(name).dims) / 2


def held_hits_obstacle(world, state: WorldState, *, blocks: bool = False) -> str | None:
    """The obstacle the full-size held block overlaps (within HELD_OBSTACLE_GAP), if any; with `blocks`,
    every other block too (for a transfer, where the held block touches nothing: on the way up from its
    support and down onto its target it rests on or near them)."""
    if state.held is None:
        return None
    B = world.block_pose(state, state.held)
    half = np.asarray(world.problem.block(state.held).dims) / 2
    return next((name for name, X, h in _around_held(world, state, blocks)
                 if boxes_overlap(B, half, X, h, HELD_OBSTACLE_GAP)), None)


def held_poses(world, state: WorldState, samples: np.ndarray) -> np.ndarray:
    """(N, 4, 4) the world pose of the block held in `state` at each arm configuration of `samples` (N, dof)."""
    return np.stack([world.fk(q) for q in np.asarray(samples, float).reshape(len(samples), -1)]) @ state.grasp


def carry_clear(world, state: WorldState, samples: np.ndarray, poses: np.ndarray | None = None) -> bool:
    """Whether the block held in `state` keeps a transfer's clearance (`held_hits_obstacle` with blocks: from every
    obstacle and block) at every arm configuration of `samples` (N, dof), all tested at once (`poses`: the held
    block's there, `held_poses`, when the caller has them)."""
    if state.held is None:
        return True
    B = held_poses(world, state, samples) if poses is None else poses
    half = np.asarray(world.problem.block(state.held).dims) / 2
    return not any(boxes_overlap_many(B, half, X, h, HELD_OBSTACLE_GAP).any()
                   for _, X, h in _around_held(world, state, True))


def is_transfer(step: PlanStep) -> bool:
    """Whether a step carries a block through free space (a place's first sub-action)."""
    return step.action.kind == "place" and step.label == step.action.labels()[0]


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
    """Move along one step's trajectory, checking every segment; returns (ok, reason, end state). A trajectory
    certified collision-free in this very scene (`Trajectory.certified_in`, `refine.timed`) is not checked again
    for contact (its joint limits, the held block's gap and height are)."""
    traj = step.trajectory
    s = state
    certified = traj.certified_in is not None and traj.certified_in.same_scene(state)
    for i, q in enumerate(traj.q):
        if not world.within_limits(q):
            return False, f"joint limit at t={t0 + traj.t[i]:.2f} s during {step.label}", s
        segment_free = world.edge_collision_free if i == 1 else world.step_collision_free  # q[i-1] checked before
        if i > 0 and not certified and not segment_free(traj.q[i - 1], q, s):
            return False, (f"contact with {_collider(world, q, s)} at t={t0 + traj.t[i]:.2f} s "
                           f"during {step.label}"), s
        s = s.with_q(q)
        hit = held_hits_obstacle(world, s, blocks=is_transfer(step))
        if hit is not None:
            return False, (f"{s.held} (held) within {1000 * HELD_OBSTACLE_GAP:.0f} mm of {hit} at "
                           f"t={t0 + traj.t[i]:.2f} s during {step.label}"), s
        if s.held is not None and world.block_pose(s, s.held)[2, 3] > carry_limit(world.problem):
            return False, f"{s.held} carried above {carry_limit(world.problem):g} m during {step.label}", s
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
    sym = facts.symbolic_state(world, s)
    if not goal_reached(sym, world.problem.goal):
        why = facts.pose_goal_errors(world.problem, {b: world.block_pose(s, b) for b in world.problem.block_names})
        return ExecutionResult(False, "plan executed but the goal does not hold" + (f" ({why})" if why else ""), s,
                               frames, t, len(plan.steps))
    poses = {b: world.block_pose(s, b) for b in world.problem.block_names}
    if not clear_of_blocks(world.fk(s.q), poses, world.problem):
        return ExecutionResult(False, "goal holds but the arm is not back clear of the blocks", s, frames, t,
                               len(plan.steps))
    return ExecutionResult(True, "", s, frames, t, len(plan.steps))
