"""The symbolic facts of a stacking state, read off its geometry: which block stands on which (within
STACK_TOLERANCE of a top centre), which surface each other block stands on, which `at_pose` goals hold.
The contact rules (contact.py), the search, the PDDL task and the physics verdict all read them here."""
from __future__ import annotations

import numpy as np

from ...state import WorldState
from .options import SymbolicState
from .types import AT_POSE_TOL_M, AT_POSE_TOL_YAW

STACK_TOLERANCE = 0.035  # m: reading the symbolic state, a block stands on another within this of its top centre


def stands_on(problem, a: str, A: np.ndarray, b: str, B: np.ndarray) -> bool:
    """Whether block a at pose A stands on block b at B: resting on its top, within STACK_TOLERANCE of its centre."""
    expect = (problem.block(a).height + problem.block(b).height) / 2
    return abs(A[2, 3] - B[2, 3] - expect) < 0.01 and np.linalg.norm(A[:2, 3] - B[:2, 3]) <= STACK_TOLERANCE


def block_under(problem, poses: dict, name: str) -> str | None:
    """The block `name` stands on, as `symbolic_state` reads a stack (None: it stands on no block)."""
    return next((o for o, T in poses.items() if o != name and stands_on(problem, name, poses[name], o, T)), None)


def symbolic_state(world, state: WorldState) -> SymbolicState:
    """Which block stands on which, read off the geometry (within STACK_TOLERANCE of a top centre); with
    surfaces in play, also which surface each other block stands on and which `at_pose` goals hold."""
    on = set()
    problem = world.problem
    names = problem.block_names
    for a in names:
        if a == state.held:
            continue
        A = state.object_poses[a]
        for b in names:
            if b == a or b == state.held:
                continue
            if stands_on(problem, a, A, b, state.object_poses[b]):
                on.add((a, b))
    surfaces = getattr(problem, "surface_names", ())
    if not surfaces:
        return SymbolicState(names, frozenset(on), held=state.held)
    tops = {a for a, _ in on}
    on_surface = set()
    for a in names:
        if a == state.held or a in tops:
            continue
        A, h = state.object_poses[a], problem.block(a).height
        for s in problem.supports:
            if s.holds_xy(A[:2, 3]) and abs(A[2, 3] - h / 2 - s.top_z) < 0.01:
                on_surface.add((a, s.name))
                break
    posed = frozenset(g.object for g in problem.goal.at_pose
                      if g.object != state.held and pose_error(problem.block(g.object), state.object_poses[g.object], g)
                      is None)
    pose_support = frozenset((g.object, problem.pose_surface(g)) for g in problem.goal.at_pose
                             if problem.pose_surface(g) is not None)
    return SymbolicState(names, frozenset(on), held=state.held, surfaces=surfaces, on_surface=frozenset(on_surface),
                         boxes=frozenset(b.name for b in problem.blocks if not b.is_cube), posed=posed,
                         pose_support=pose_support)


def pose_goal_errors(problem, poses: dict) -> str:
    """The `at_pose` goals that do not hold at these block poses, as one phrase ("" when all do)."""
    errs = [pose_error(problem.block(g.object), poses[g.object], g) for g in problem.goal.at_pose]
    return "; ".join(e for e in errs if e)


def pose_error(spec, P: np.ndarray, goal) -> str | None:
    """Why a block at pose P is not at its `at_pose` goal (AT_POSE_TOL_M, AT_POSE_TOL_YAW), or None."""
    d = float(np.linalg.norm(P[:3, 3] - np.asarray(goal.position)))
    period = np.pi / 2 if abs(spec.dims[0] - spec.dims[1]) < 1e-9 else np.pi  # a square top: a quarter turn
    yaw = float(np.arctan2(P[1, 0], P[0, 0]))
    err = abs((yaw - goal.yaw + period / 2) % period - period / 2)
    if d > AT_POSE_TOL_M or err > AT_POSE_TOL_YAW:
        return f"{spec.name} is {100 * d:.1f} cm and {err:.2f} rad from its goal pose"
    return None
