"""OMPL planning for the base: Reeds-Shepp curves (a car-like base that may reverse) in the yard,
states checked by Drake's collision checker, the path interpolated densely and certified.

All OMPL objects live inside the call (no "nanobind: leaked" at exit); OMPL's global seed is set by
tamp.motion.seed_planning, so the same seed gives the same path.
"""
from __future__ import annotations

import math

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from ...motion import GoalInCollision, MotionError, PlanningTimeout, StartInCollision
from ...motion.ompl_planner import quiet_ompl
from .task import wrap

WAYPOINT_STEP = 0.05  # m of Reeds-Shepp path length between returned waypoints
CHECK_STEP = 0.02  # m of path between state checks while planning
MAX_CHECKS = 20000  # state validity checks one query may spend (counted, not timed; ~1 s on an idle core)


def _q(st) -> np.ndarray:
    return np.array([st.getX(), st.getY(), st.getYaw()])


def plan_base_path(world, start: np.ndarray, goal: np.ndarray, *, max_checks: int = MAX_CHECKS,
                   planner: str = "RRTConnect") -> np.ndarray:
    """Waypoints (N, 3) of a collision-free Reeds-Shepp path from `start` to `goal` (planar q vectors: x, y, yaw),
    searched within `max_checks` state validity checks (counted, so the same seed gives the same path
    under any machine load).

    Raises StartInCollision, GoalInCollision (also for poses outside the yard), PlanningTimeout, or
    MotionError when the dense path fails certification (every waypoint inside the yard, every
    consecutive pair checked as a straight segment by Drake every world.edge_step).
    """
    quiet_ompl()
    if not world.in_bounds(start) or not world.collision_free(start):
        raise StartInCollision(f"start pose in collision or outside the yard: {np.round(start, 3).tolist()}")
    if not world.in_bounds(goal):
        raise GoalInCollision(f"goal pose outside the yard: {np.round(goal, 3).tolist()}")
    if not world.collision_free(goal):
        raise GoalInCollision(f"goal pose in collision with {', '.join(world.colliders(goal))}: "
                              f"{np.round(goal, 3).tolist()}")
    space = ob.ReedsSheppStateSpace(float(world.problem.robot.turning_radius))
    bounds = ob.RealVectorBounds(2)
    (lx, ly), (hx, hy) = world.bounds
    bounds.setLow(0, lx), bounds.setLow(1, ly), bounds.setHigh(0, hx), bounds.setHigh(1, hy)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    checks = [0]

    def spent() -> bool:
        return checks[0] >= max_checks

    def valid(s) -> bool:  # once the budget is spent OMPL only simplifies: refuse
        if spent():
            return False
        checks[0] += 1
        # Reeds-Shepp curves between states inside the bounds may leave them: bounds are part of validity
        return world.in_bounds(_q(s)) and world.collision_free(_q(s))

    si.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(CHECK_STEP / space.getMaximumExtent())
    si.setup()
    s0, s1 = si.allocState(), si.allocState()
    for st, q in ((s0, start), (s1, goal)):
        st.setX(float(q[0])), st.setY(float(q[1])), st.setYaw(wrap(float(q[2])))  # SO2 bounds: [-pi, pi)
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(s0, s1, 1e-6)
    pl = getattr(og, planner)(si)
    pl.setProblemDefinition(pdef)
    pl.setup()
    if si.checkMotion(s0, s1):  # the direct Reeds-Shepp curve is free
        path = og.PathGeometric(si, s0, s1)
    else:
        pl.solve(ob.plannerOrTerminationCondition(ob.PlannerTerminationCondition(spent),
                                                  ob.exactSolnPlannerTerminationCondition(pdef)))
        if not pdef.hasExactSolution():
            raise PlanningTimeout(f"no Reeds-Shepp path found by {planner} within {max_checks} validity checks")
        path = pdef.getSolutionPath()
        ps = og.PathSimplifier(si)
        ps.reduceVertices(path)
        ps.partialShortcutPath(path)
        ps.reduceVertices(path)
        del ps
    path.interpolate(max(2, int(math.ceil(path.length() / WAYPOINT_STEP)) + 1))
    w = np.array([_q(s) for s in path.getStates()])
    del path, pl, pdef
    w[0], w[-1] = start, goal
    for a, b in zip(w[:-1], w[1:]):
        if not world.in_bounds(b):
            raise MotionError(f"path failed certification: it leaves the yard at {np.round(b, 3).tolist()}")
        if not world.edge_collision_free(a, b):
            raise MotionError(f"path failed certification: segment at {np.round(a, 3).tolist()} "
                              f"touches {', '.join(world.colliders(b)) or 'something'}")
    return w


def path_length(w: np.ndarray) -> float:
    """Length in the plane (m) of a waypoint path."""
    return float(np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1).sum()) if len(w) > 1 else 0.0
