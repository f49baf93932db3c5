"""Run a plan in the world and check what really happens: collisions along every trajectory,
joint limits, grasps and releases by the contact rules, block heights, time, and the goal."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import kinematics, physics
from .options import goal_reached
from .plan import Plan, PlanStep
from .state import WorldState

MAX_BLOCK_Z = 0.55  # m: a block carried above this is a failure (as in the papers' data)
CLEARANCE = 0.03  # m: at the end the TCP must be this far above every block top


@dataclass(frozen=True)
class ExecutionNoise:
    """Stochastic execution (datagen): the arm ends a grasp or release off its goal by this much."""

    xy: float = 0.0  # m, uniform in [-xy, xy] on x and y of the TCP
    yaw: float = 0.0  # rad, uniform


@dataclass(eq=False)
class ExecutionResult:
    """Whether the executed plan reached the goal, why not, and the state timeline."""

    success: bool
    reason: str
    final_state: WorldState
    frames: list = field(default_factory=list)  # (t, WorldState)
    duration_s: float = 0.0
    steps_done: int = 0


def _collider(world, q, state) -> str:
    """Names of what the robot touches at q (for the failure message)."""
    world._sync_held(state)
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


def _perturbed(world, state: WorldState, noise: ExecutionNoise, rng) -> WorldState:
    if noise.xy == 0 and noise.yaw == 0:
        return state
    X = world.fk(state.q)
    c, s_ = np.cos(rng.uniform(-noise.yaw, noise.yaw)), np.sin(rng.uniform(-noise.yaw, noise.yaw))
    R = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])
    Y = np.array(X)
    Y[:3, :3] = R @ X[:3, :3]
    Y[:2, 3] += rng.uniform(-noise.xy, noise.xy, 2)
    q = kinematics.closest_ik(Y, state.q, world.X_world_base)
    return state if q is None else state.with_q(q)


def execute(world, state: WorldState, plan: Plan, *, noise: ExecutionNoise | None = None,
            rng: np.random.Generator | None = None, time_limit_s: float | None = None) -> ExecutionResult:
    """Execute `plan` from `state`; the result says whether the goal was really reached."""
    time_limit_s = world.problem.time_limit_s if time_limit_s is None else time_limit_s
    noise = noise or ExecutionNoise()
    rng = rng or np.random.default_rng(0)
    frames: list = [(0.0, state)]
    t = 0.0
    s = state
    for n, step in enumerate(plan.steps):
        sub = step.label.split(":")[1]
        if sub in ("close_gripper", "open_gripper"):
            s = _perturbed(world, s, noise, rng)
            out = physics.grasp(world, s, step.action.block) if sub == "close_gripper" else physics.release(world, s)
            if not out.ok:
                return ExecutionResult(False, f"{step.label}: {out.reason}", s, frames, t, n)
            s = out.state
            t += step.trajectory.duration
            frames.append((t, s))
            continue
        if np.abs(step.trajectory.q[0] - s.q).max() > 1e-3:
            # after noise the arm is not where the plan starts: move there first (checked)
            if not world.edge_collision_free(s.q, step.trajectory.q[0], s):
                return ExecutionResult(False, f"contact with {_collider(world, step.trajectory.q[0], s)} "
                                       f"correcting into {step.label}", s, frames, t, n)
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
