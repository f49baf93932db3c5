"""A plan's arm motions as timed joint trajectories (joint names, positions, velocities, accelerations, absolute
times) with the gripper commands between them, and their check against a robot's joint limits (its
`RobotDescription`'s)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..robot import RobotDescription
from .timing import LIMIT_TOL

STILL = 1e-9  # rad: a step whose joints move less than this is no arm motion (a gripper hold)


@dataclass(frozen=True, eq=False)
class JointLimits:
    """A robot's joint names and its position (rad), velocity (rad/s) and acceleration (rad/s^2) limits."""

    robot: str
    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @classmethod
    def of(cls, robot: RobotDescription) -> "JointLimits":
        """The limits a robot description publishes (the acceleration limit is the one its plans are timed with)."""
        return cls(robot.name, robot.joint_names, np.array(robot.lower), np.array(robot.upper),
                   np.array(robot.max_velocity), np.array(robot.max_acceleration))


@dataclass(frozen=True, eq=False)
class Segment:
    """One arm motion: absolute times t (s from the plan's start), positions, velocities, accelerations, and
    the gripper opening (m) it runs with."""

    label: str
    option: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    gripper: float


@dataclass(frozen=True)
class GripperCommand:
    """Set the gripper opening to `width` (m) at time `t` (s from the plan's start), taking `duration` s."""

    t: float
    width: float
    duration: float
    label: str


@dataclass(frozen=True, eq=False)
class RobotTrajectory:
    """A whole plan for the robot: its arm motions in order and its gripper commands."""

    joint_names: tuple[str, ...]
    segments: tuple[Segment, ...]
    gripper: tuple[GripperCommand, ...]

    @property
    def duration(self) -> float:
        """Seconds from the plan's start to the end of its last motion or gripper command."""
        ends = [s.t[-1] for s in self.segments] + [g.t + g.duration for g in self.gripper]
        return float(max(ends, default=0.0))


def accelerations(t: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Joint accelerations of sampled velocities: central differences (one-sided at the ends)."""
    if len(t) < 2:
        return np.zeros_like(qd)
    return np.gradient(qd, t, axis=0, edge_order=1)


def from_plan(plan: Any, joint_names: tuple[str, ...]) -> RobotTrajectory:
    """The timed plan's arm motions (absolute times) and a gripper command wherever a step's opening changes."""
    segments, commands, t0, width = [], [], 0.0, None
    for step in plan.steps:
        traj = step.trajectory
        moves = len(traj.q) > 1 and np.max(np.abs(traj.q - traj.q[0])) > STILL
        if width is None or abs(step.gripper - width) > 1e-9:  # a hold's time is the gripper's; else at once
            commands.append(GripperCommand(t0, float(step.gripper), 0.0 if moves else float(traj.duration), step.label))
            width = float(step.gripper)
        if moves:
            t = t0 + np.asarray(traj.t, float)
            qd = np.asarray(traj.qd, float)
            segments.append(Segment(step.label, str(step.action), t, np.asarray(traj.q, float), qd,
                                    accelerations(t, qd), width))
        t0 += float(traj.duration)
    return RobotTrajectory(tuple(joint_names), tuple(segments), tuple(commands))


@dataclass(frozen=True)
class LimitCheck:
    """Every point checked against the limits: the violations (one line each) and the peak use of each limit."""

    violations: tuple[str, ...]
    peaks: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.violations


KINDS = (("position", "rad"), ("velocity", "rad/s"), ("acceleration", "rad/s^2"))


def _usage(kind: str, values: np.ndarray, limits: JointLimits) -> tuple[np.ndarray, np.ndarray]:
    """Per sample and joint, the fraction of the limit used, and the limit that applies."""
    if kind == "position":
        bound = np.where(values >= 0, limits.upper, limits.lower)
        return values / bound, bound
    bound = np.broadcast_to(limits.velocity if kind == "velocity" else limits.acceleration, values.shape)
    return np.abs(values) / bound, bound


def _percent(used: float) -> str:
    """A share of a limit as a percentage, with as many decimals as it takes for a value over the limit not to
    read 100% (1.0013 -> '100.1%')."""
    for decimals in range(0, 4):
        text = f"{100 * used:.{decimals}f}"
        if used <= 1.0 or float(text) > 100.0:
            return f"{text}%"
    return f"{100 * used:.4f}%"


def check_limits(traj: RobotTrajectory, limits: JointLimits, tol: float = LIMIT_TOL) -> LimitCheck:
    """Check every point's positions, velocities and accelerations; a value over its limit (by more than the
    relative `tol` the time parameterization allows) is a violation naming the joint, the value and the time."""
    violations, peaks = [], []
    for kind, unit in KINDS:
        peak = (0.0, "", 0.0)
        for seg in traj.segments:
            values = {"position": seg.q, "velocity": seg.qd, "acceleration": seg.qdd}[kind]
            used, bound = _usage(kind, values, limits)
            i, j = np.unravel_index(int(np.argmax(used)), used.shape)
            if used[i, j] > peak[0]:
                peak = (float(used[i, j]), limits.names[j], float(seg.t[i]))
            for j in np.flatnonzero((used > 1.0 + tol).any(axis=0)):
                i = int(np.argmax(used[:, j] > 1.0 + tol))  # the first time this joint is over
                violations.append(f"{kind} of {limits.names[j]} {values[i, j]:.3f} {unit} at t={seg.t[i]:.3f} s "
                                  f"({seg.label}) is over the {limits.robot}'s limit {abs(bound[i, j]):.3f} {unit} "
                                  f"({_percent(used[i, j])} of it)")
        if peak[1]:
            peaks.append(f"peak {kind} {100 * peak[0]:.0f}% of the limit at joint {peak[1]} (t={peak[2]:.2f} s)")
    return LimitCheck(tuple(violations), tuple(peaks))
