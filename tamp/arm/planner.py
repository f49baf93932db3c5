"""`MotionPlanner`: the World adapter of `plan_joint_path` (goals as configurations or TCP poses)."""
from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..motion.core import DEFAULT_MAX_CHECKS, GoalInCollision, JointPath, NoIKSolution
from ..motion.ompl_planner import DEFAULT_RANGE, PLANNERS, SHORTCUT_CHECKS, EdgeFn, PlannerOptions, plan_joint_path
from ..motion.trajectory import Trajectory
from .certify import certify_edge, certify_path
from .edges import edge_free_bisect
from .timing import time_parameterize

if TYPE_CHECKING:
    from ..state import WorldState
    from .world import ArmWorld


SHORTCUT_PADDING = 0.003  # m: the shortcut's edges keep this clearance from the environment (at their samples),
# so that they pass certification and the timed spline through them (which cuts corners by a few mrad) does too
STRICT_MAX_STEPS = 300  # clearance queries an edge may cost while re-planning around a rejected edge
BOUNDS_MARGIN = 1.0  # rad: the search box is start and goals padded by this (None: the joint limits)


def search_bounds(start: np.ndarray, goals: np.ndarray, margin: float | None, lower: np.ndarray,
                  upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint box spanned by start and goals, padded by `margin`, within the joint limits `lower`..`upper`."""
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    if margin is None:
        return lo, hi
    pts = np.vstack([start, goals])
    return np.maximum(pts.min(axis=0) - margin, lo), np.minimum(pts.max(axis=0) + margin, hi)


def _is_pose(goal) -> bool:
    a = np.asarray(goal, dtype=float)
    return a.shape == (4, 4)


def colliding_pairs_of(world, configurations, state) -> list | None:
    """Each configuration's body pairs in contact (`world.colliding_pairs`, one query each), in order; None where
    the world cannot name them."""
    pairs_of = getattr(world, "colliding_pairs", None)
    if not callable(pairs_of) or len(configurations) == 0:
        return None
    return [pairs_of(q, state) for q in configurations]


def colliding_summary(pairs: list | None, most: int = 3) -> str:
    """': left_finger with blocker (8 of 8), forearm_link with box (3 of 8)': the body pairs in contact over the
    configurations whose pairs are `pairs` (`colliding_pairs_of`), most frequent first (at most `most`); "" for
    None."""
    if not pairs:
        return ""
    counts: dict[tuple[str, str], int] = {}
    for found in pairs:
        for pair in found:
            counts[pair] = counts.get(pair, 0) + 1
    if not counts:
        return ""
    top = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))[:most]
    more = f", and {len(counts) - most} other pair{'s' if len(counts) - most > 1 else ''}" if len(counts) > most else ""
    return ": " + ", ".join(f"{a} with {b} ({c} of {len(pairs)})" for (a, b), c in top) + more


def colliding_example(configurations, pairs: list | None, state):
    """(the state at the configuration with the fewest bodies in contact, those pairs), for a failure recording that
    shows the collision; None for None pairs (`colliding_pairs_of`)."""
    if not pairs:
        return None
    from dataclasses import replace

    q, found = min(zip(configurations, pairs), key=lambda qp: len(qp[1]))
    return replace(state, q=np.asarray(q, float)), tuple(found)


class MotionPlanner:
    """Plans certified joint paths in a World: OMPL search, Drake collision checks, certification.

    `edge_check`: "bisect" (default) checks an edge's `world.edge_step` samples in bisection order
    (`edges.edge_free_bisect`); "drake" uses `world.edge_collision_free` (same samples, in order).
    The search box is start and goals padded by `bounds_margin` rad (None: the joint limits).
    `shortcut_checks`: edge checks the path shortening may spend after the search (0: OMPL's
    simplification and the greedy vertex shortcut only; see `ompl_planner.random_shortcut`), whose
    edge checks pad every robot-environment pair by `shortcut_padding` m.
    """

    def __init__(self, world: "ArmWorld", planner: str = "RRTConnect", *, seed: int | None = None,
                 max_checks: int = DEFAULT_MAX_CHECKS, certify: bool = True, simplify: bool = True,
                 rng_range: float | None = DEFAULT_RANGE, stop_at_first: bool = True,
                 bounds_margin: float | None = BOUNDS_MARGIN, edge_check: str = "bisect",
                 shortcut_checks: int = SHORTCUT_CHECKS, shortcut_padding: float = SHORTCUT_PADDING) -> None:
        if planner not in PLANNERS:
            raise ValueError(f"unknown OMPL planner {planner!r}; available: {', '.join(PLANNERS)}")
        self.world = world
        self.planner = planner
        self.seed = seed
        self.max_checks = max_checks
        self.certify_paths = certify
        self.simplify = simplify
        self.rng_range = rng_range
        self.stop_at_first = stop_at_first
        self.bounds_margin = bounds_margin
        if edge_check not in ("bisect", "drake"):
            raise ValueError(f"edge_check must be 'bisect' or 'drake', not {edge_check!r}")
        self.edge_check = edge_check
        self.shortcut_checks = int(shortcut_checks)
        self.shortcut_padding = float(shortcut_padding)

    def goal_configurations(self, goal, start_q: np.ndarray) -> np.ndarray:
        """(K, dof) candidate goal configurations: the given ones, or all IK solutions of a 4x4 pose."""
        if _is_pose(goal):
            sols = self.world.ik(np.asarray(goal, float), q_near=np.asarray(start_q, float))
            if not sols:
                p = np.round(np.asarray(goal, float)[:3, 3], 3).tolist()
                raise NoIKSolution(f"no IK solution: the target pose at {p} is out of reach "
                                   "or outside the joint limits")
            return np.array(sols)
        dof = self.world.robot_description.dof
        if isinstance(goal, Sequence) and not isinstance(goal, np.ndarray):
            return np.array([np.asarray(g, float).reshape(dof) for g in goal])
        return np.asarray(goal, float).reshape(-1, dof)

    def plan(self, start_q: np.ndarray, goal, state: "WorldState", max_checks: int | None = None,
             *, edge_validator: bool = True, seed: int | None = None) -> JointPath:
        """A certified path from start_q to `goal` (a configuration, configurations (K, dof) or a 4x4 TCP pose),
        within `max_checks` validity checks (default: the planner's).

        `edge_validator=False` lets OMPL check states every 0.02 rad instead (for comparison).
        """
        w = self.world
        start_q = np.asarray(start_q, float)
        goals = self.goal_configurations(goal, start_q)
        cert = strict = None
        if self.certify_paths:
            cert = lambda a, b: certify_edge(w, a, b, state)  # noqa: E731
            strict = lambda a, b: certify_edge(w, a, b, state, max_steps=STRICT_MAX_STEPS)  # noqa: E731
        robot = w.robot_description
        inside = goals[[robot.within_limits(g) for g in goals]]
        lower, upper = search_bounds(start_q, inside if len(inside) else goals, self.bounds_margin, robot.lower,
                                     robot.upper)
        try:
            options = PlannerOptions(planner=self.planner,
                                     max_checks=self.max_checks if max_checks is None else max_checks,
                                     seed=self.seed if seed is None else seed, simplify=self.simplify,
                                     resolution=w.edge_step, rng_range=self.rng_range,
                                     stop_at_first=self.stop_at_first, shortcut_checks=self.shortcut_checks)
            return plan_joint_path(
                start_q, goals,
                state_free=lambda q: w.collision_free(q, state),
                edge_free=self._edge_fn(state) if edge_validator else None,
                lower=lower, upper=upper, certify_edge=cert, strict_edge=strict,
                shortcut_edge=self.shortcut_edge(state), options=options)
        except GoalInCollision as e:
            if not _is_pose(goal) or "outside" in str(e):
                raise
            n = len(goals)
            pairs = colliding_pairs_of(w, goals, state)  # one clearance query per goal, for the message and the example
            err = GoalInCollision(f"goal in collision: all {n} IK solution{'s' if n > 1 else ''} "
                                  f"of the target pose collide{colliding_summary(pairs)}")
            err.collision = colliding_example(goals, pairs, state)
            raise err from None

    def _edge_fn(self, state: "WorldState"):
        w = self.world
        if self.edge_check == "drake":
            return lambda a, b: w.edge_collision_free(a, b, state)
        return lambda a, b: edge_free_bisect(w, a, b, state)

    def shortcut_edge(self, state: "WorldState") -> EdgeFn:
        """The edge check `plan` shortens its paths with in `state`: the planner's own, every robot-environment pair
        padded by `shortcut_padding` m (so that the shortened path keeps that clearance)."""
        w, base, pad = self.world, self._edge_fn(state), self.shortcut_padding
        if pad <= 0:
            return base

        def edge(a, b):
            checker = w.checker
            saved = np.array(checker.GetPaddingMatrix(), copy=True)  # (the binding returns a live view)
            checker.SetPaddingAllRobotEnvironmentPairs(pad)
            try:
                return base(a, b)
            finally:
                checker.SetPaddingMatrix(saved)
        return edge

    def certify(self, waypoints: np.ndarray, state: "WorldState") -> bool:
        """Independent continuous re-check of a polyline in this World."""
        return certify_path(self.world, waypoints, state)

    def trajectory(self, path: JointPath, state: "WorldState", *, dt: float = 0.02,
                   vmax: float | np.ndarray | None = None, amax: float | np.ndarray | None = None) -> Trajectory:
        """Time-parameterized path whose dt samples are themselves certified (polyline through them); the limits
        default to the robot description's."""
        robot = self.world.robot_description
        vmax = robot.max_velocity if vmax is None else vmax
        amax = robot.max_acceleration if amax is None else amax
        return time_parameterize(path.waypoints, vmax=vmax, amax=amax, dt=dt,
                                 check=lambda q: certify_path(self.world, q, state))
