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
ACCEL = 1.0  # m/s^2 along the path: from rest, to rest at the end and at every cusp (where it reverses)


def _trapezoid_times(s: np.ndarray, vmax: float, amax: float) -> np.ndarray:
    """Times at the arc lengths `s` (from 0, increasing) of a rest-to-rest trapezoidal speed profile."""
    total = float(s[-1])
    ramp = min(vmax ** 2 / (2 * amax), total / 2)  # length speeding up (and slowing down)
    peak = max(np.sqrt(2 * amax * ramp), 1e-9)
    t_ramp = peak / amax
    t_end = 2 * t_ramp + (total - 2 * ramp) / peak
    return np.where(s <= ramp, np.sqrt(2 * np.maximum(s, 0.0) / amax),
                    np.where(s <= total - ramp, t_ramp + (s - ramp) / peak,
                             t_end - np.sqrt(2 * np.maximum(total - s, 0.0) / amax)))


def time_base_path(waypoints: np.ndarray) -> Trajectory:
    """Timing of a base path that a 50 kg base can follow: between cusps (and the ends) a trapezoidal
    profile, at most SPEED (each segment's turn counts as turn / TURN_RATE of driving) and ACCEL, from
    and to rest; velocities by finite differences, zero at both ends and at the cusps."""
    w = np.asarray(waypoints, float)
    if len(w) == 1:
        return Trajectory(np.array([0.0, 0.5]), np.array([w[0], w[0]]), np.zeros((2, w.shape[1])), method="hold")
    step = np.diff(w[:, :2], axis=0)
    d = np.linalg.norm(step, axis=1)
    turn = np.abs([wrap(b - a) for a, b in zip(w[:-1, 2], w[1:, 2])])
    length = np.maximum(np.maximum(d, turn * SPEED / TURN_RATE), 1e-3 * SPEED)
    ahead = step[:, 0] * np.cos(w[:-1, 2]) + step[:, 1] * np.sin(w[:-1, 2])  # > 0 forwards, < 0 reversing
    sign = np.sign(np.where(d > 1e-9, ahead, 0.0))
    for i in range(1, len(sign)):  # a pure turn keeps its neighbour's direction
        sign[i] = sign[i] or sign[i - 1]
    cusps = [0] + [i for i in range(1, len(sign)) if sign[i] * sign[i - 1] < 0] + [len(sign)]
    t = np.zeros(len(w))
    for a, b in zip(cusps[:-1], cusps[1:]):  # segments a..b-1 drive one way
        s = np.concatenate([[0.0], np.cumsum(length[a:b])])
        t[a:b + 1] = t[a] + _trapezoid_times(s, SPEED, ACCEL)
    qd = np.zeros_like(w)
    qd[1:-1] = (w[2:] - w[:-2]) / (t[2:] - t[:-2])[:, None]
    qd[cusps[1:-1]] = 0.0
    return Trajectory(t, w, qd, method="trapezoidal")


def timed(step: PlanStep, world=None) -> PlanStep:
    """The step with its trajectory (the waypoints are already certified)."""
    if step.trajectory is not None:
        return step
    return replace(step, trajectory=time_base_path(step.waypoints))


class DriveRefiner:
    """Turns (state, investigate(o), proposal) into a certified drive; counts the work in `stats`."""

    def __init__(self, world, stats: SearchStats, seed: int = 0, max_checks: int | None = None) -> None:
        self.world, self.stats, self.max_checks = world, stats, max_checks or MAX_CHECKS
        # id(end state) -> (that state, drive time from the search's start to it): a plan's drives add up
        # against the episode's time limit (the state is kept so that its id stays its own)
        self._elapsed: dict[int, tuple[WorldState, float]] = {}

    def refine(self, state: WorldState, action, proposal: GoalProposal) -> Refinement:
        problem = self.world.problem
        goal = q_of_pose(proposal.pose)
        dist, facing = standoff_error(problem, action.target, goal)
        if abs(dist) > problem.standoff.distance_tol or facing > problem.standoff.facing_tol:
            return Refinement(False, f"{action}: not a standoff pose of {action.target} (distance off by "
                                     f"{dist:+.2f} m, facing off by {np.degrees(facing):.0f} deg)", kind="standoff")
        t = time.perf_counter()
        self.stats.motion_calls += 1
        try:
            waypoints = plan_base_path(self.world, np.array(state.q), goal, max_checks=self.max_checks)
        except MotionError as err:
            return Refinement(False, f"{action}: {err}", kind=err.kind)
        finally:
            self.stats.motion_time_s += time.perf_counter() - t
        label = action.labels()[0]
        elapsed = self._elapsed.get(id(state), (None, 0.0))[1] + time_base_path(waypoints).duration
        if elapsed > problem.episode_time_limit_s:  # no plan through this drive ends in time
            return Refinement(False, f"{action}: the drive ends at t={elapsed:.1f} s, past the episode's "
                                     f"{problem.episode_time_limit_s:g} s", kind="episode_time")
        step = PlanStep(action, label, np.array(proposal.pose), 0.0, waypoints, start_state=state)
        end = state.with_q(waypoints[-1])
        self._elapsed[id(end)] = (end, elapsed)
        return Refinement(True, steps=(step,), end_state=end)
