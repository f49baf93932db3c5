"""Refine investigate(object) and a proposed standoff pose into a verified drive, and time it.

The proposal must be a standoff pose of the object (the option's postcondition) and collision-free;
the drive is an OMPL Reeds-Shepp path (tamp.domains.navigate.motion), certified segment by segment.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from ...motion import MotionError, Trajectory
from ...plan import PlanStep, Refinement, SearchStats
from ...protocol import GoalProposal
from ...state import WorldState
from .motion import MAX_CHECKS, plan_base_path
from .task import q_of_pose, standoff_error, wrap

SPEED = 1.0  # m/s along the path (a Husky's top speed)
TURN_RATE = 1.5  # rad/s


def time_base_path(waypoints: np.ndarray) -> Trajectory:
    """Constant-speed timing of a base path: each segment takes the longer of distance / SPEED and
    turn / TURN_RATE; velocities by finite differences, zero at both ends."""
    w = np.asarray(waypoints, float)
    if len(w) == 1:
        return Trajectory(np.array([0.0, 0.5]), np.array([w[0], w[0]]), np.zeros((2, 6)), method="hold")
    d = np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1)
    turn = np.abs([wrap(b - a) for a, b in zip(w[:-1, 5], w[1:, 5])])
    dt = np.maximum(np.maximum(d / SPEED, turn / TURN_RATE), 1e-3)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    qd = np.zeros_like(w)
    qd[1:-1] = (w[2:] - w[:-2]) / (t[2:] - t[:-2])[:, None]
    return Trajectory(t, w, qd, method="constant_speed")


def timed(step: PlanStep, world=None) -> PlanStep:
    """The step with its trajectory (the waypoints are already certified)."""
    if step.trajectory is not None:
        return step
    return replace(step, trajectory=time_base_path(step.waypoints))


class DriveRefiner:
    """Turns (state, investigate(o), proposal) into a certified drive; counts the work in `stats`."""

    def __init__(self, world, stats: SearchStats, seed: int = 0, max_checks: int | None = None) -> None:
        self.world, self.stats, self.max_checks = world, stats, max_checks or MAX_CHECKS

    def refine(self, state: WorldState, action, proposal: GoalProposal) -> Refinement:
        problem = self.world.problem
        goal = q_of_pose(proposal.pose)
        dist, facing = standoff_error(problem, action.target, goal)
        if abs(dist) > problem.standoff.distance_tol or facing > problem.standoff.facing_tol:
            return Refinement(False, f"{action}: not a standoff pose of {action.target} (distance off by "
                                     f"{dist:+.2f} m, facing off by {np.degrees(facing):.0f} deg)")
        t = time.perf_counter()
        self.stats.motion_calls += 1
        try:
            waypoints = plan_base_path(self.world, np.array(state.q), goal, max_checks=self.max_checks)
        except MotionError as err:
            return Refinement(False, f"{action}: {err}")
        finally:
            self.stats.motion_time_s += time.perf_counter() - t
        label = action.labels()[0]
        step = PlanStep(action, label, np.array(proposal.pose), 0.0, waypoints, start_state=state)
        return Refinement(True, steps=(step,), end_state=state.with_q(waypoints[-1]))
