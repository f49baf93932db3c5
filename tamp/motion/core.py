"""Value objects and typed failures of motion planning, for any robot: `JointPath`, `MotionError` and its kinds."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


# The work one motion query may spend, counted in validity checks (configurations + edges), not in
# seconds: the same query and seed then give the same answer on an idle laptop and a loaded node.
# About 1 s of checks on an idle 2-core machine; a query that needs more is reported infeasible.
DEFAULT_MAX_CHECKS = 5000


class MotionError(Exception):
    """A motion could not be planned; the message says why in one line, `kind` names the rule that failed
    (counted per option by a solve's diagnosis: tamp.diagnosis)."""

    kind = "motion"

    def __init__(self, message: str = "", kind: str | None = None) -> None:
        super().__init__(message)
        if kind is not None:
            self.kind = kind


class StartInCollision(MotionError):
    """The start configuration itself collides (or lies outside the joint limits)."""

    kind = "start_collision"


class GoalInCollision(MotionError):
    """Every goal configuration collides (or lies outside the joint limits)."""

    kind = "goal_collision"


class NoIKSolution(MotionError):
    """A target pose has no inverse-kinematics solution within the joint limits."""

    kind = "ik"


class PlanningTimeout(MotionError):
    """No (certified) path was found within the query's check budget."""

    kind = "no_path"


class CartesianPathError(MotionError):
    """A straight tool line cannot be followed: IK branch jump, no IK, or a collision along it."""

    kind = "straight_line"


def path_length(waypoints: np.ndarray) -> float:
    """Joint-space length of a polyline: the sum of the L2 norms of its segments (rad)."""
    w = np.asarray(waypoints, float)
    return float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum()) if len(w) > 1 else 0.0


@dataclass(frozen=True, eq=False)
class JointPath:
    """A joint-space polyline (N, joints) and how it was obtained; `certified` means every edge
    passed the independent continuous re-check of `tamp.arm.certify`."""

    waypoints: np.ndarray
    planner: str
    planning_time_s: float
    edge_checks: int
    state_checks: int
    length_before_simplify: float
    length_after: float
    certified: bool
    certify_time_s: float = 0.0
    attempts: int = 1
    extras: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        w = np.array(self.waypoints, dtype=float, ndmin=2)
        w.flags.writeable = False
        object.__setattr__(self, "waypoints", w)

    @property
    def start(self) -> np.ndarray:
        return self.waypoints[0]

    @property
    def goal(self) -> np.ndarray:
        return self.waypoints[-1]

    def __len__(self) -> int:
        return len(self.waypoints)
