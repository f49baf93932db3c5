"""The navigation task model: the option investigate(object), its label, the symbolic state, goal tests,
and the standoff geometry every part uses (the goal set of investigate(object)).

Robot poses are WorldState.q vectors (x, y, yaw) (`BASE_JOINTS`). Files written before (plan files, datasets)
stored the six numbers (x, y, 0, 0, 0, yaw): `migrate_q`, the domain's one migration place, reads them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...state import ROOT_LABEL
from .types import NavGoal, NavProblem

SUBACTIONS = ("drive",)
BASE_JOINTS = ("x", "y", "yaw")  # the base pose as WorldState.q


@dataclass(frozen=True, order=True)
class Investigate:
    """The option investigate(object): drive to a standoff pose facing the object."""

    target: str
    kind = "investigate"

    def __str__(self) -> str:
        return f"investigate({self.target})"

    @property
    def block(self) -> str:  # the option's object, under the name the stacking options use
        return self.target

    def labels(self) -> tuple[str, ...]:
        """The option's sub-action labels ("investigate(barrel):drive")."""
        return tuple(f"investigate({self.target}):{s}" for s in SUBACTIONS)


@dataclass(frozen=True)
class NavSymbolic:
    """What the task layer knows: the objects, and the one whose standoff the robot stands at (if any)."""

    objects: tuple[str, ...]
    at: str | None = None


def label_vocabulary(problem: NavProblem) -> tuple[str, ...]:
    """"none", then each object's option label, in the problem's object order."""
    return (ROOT_LABEL,) + tuple(l for o in problem.object_names for l in Investigate(o).labels())


def all_actions(objects) -> list[Investigate]:
    return [Investigate(o) for o in objects]


def objects_of(vocab) -> tuple[str, ...]:
    """The objects a navigation vocabulary names."""
    return tuple(l[len("investigate("):-len("):drive")] for l in vocab
                 if l.startswith("investigate(") and l.endswith("):drive"))


def legal_actions(s: NavSymbolic) -> list[Investigate]:
    """Investigate any object but the one the robot is at."""
    return [Investigate(o) for o in s.objects if o != s.at]


def goal_reached(s: NavSymbolic, goal: NavGoal) -> bool:
    return s.at == goal.investigate


def goal_progress(s: NavSymbolic, goal: NavGoal) -> float:
    return 1.0 if goal_reached(s, goal) else 0.0


# -- standoff geometry ---------------------------------------------------------------------------

def wrap(a: float) -> float:
    """An angle in [-pi, pi)."""
    return float((a + math.pi) % (2 * math.pi) - math.pi)


def standoff_distance(problem: NavProblem, name: str) -> float:
    """Centre-to-centre distance of a standoff pose of the object."""
    return problem.object(name).radius + problem.robot.half_length + problem.standoff.gap


def standoff_q(problem: NavProblem, name: str, bearing: float, radial: float = 0.0) -> np.ndarray:
    """The standoff pose (q: x, y, yaw) at `bearing` (direction from the object's centre to the robot), facing
    the object; `radial` moves it along the bearing."""
    o = problem.object(name)
    d = standoff_distance(problem, name) + radial
    x, y = o.position[0] + d * math.cos(bearing), o.position[1] + d * math.sin(bearing)
    return np.array([x, y, wrap(bearing + math.pi)])


def standoff_error(problem: NavProblem, name: str, q) -> tuple[float, float]:
    """(distance error in m, facing error in rad) of pose q as a standoff of the object."""
    o = problem.object(name)
    dx, dy = o.position[0] - q[0], o.position[1] - q[1]
    dist = math.hypot(dx, dy)
    return dist - standoff_distance(problem, name), abs(wrap(math.atan2(dy, dx) - q[2]))


def at_standoff(problem: NavProblem, name: str, q) -> bool:
    """Whether q is a standoff pose of the object within the problem's tolerances."""
    d, f = standoff_error(problem, name, q)
    return abs(d) <= problem.standoff.distance_tol and f <= problem.standoff.facing_tol


def at_object(problem: NavProblem, q) -> str | None:
    """The object whose standoff the pose q is (None if none)."""
    return next((o for o in problem.object_names if at_standoff(problem, o, q)), None)


def symbolic_state(world, state) -> NavSymbolic:
    return NavSymbolic(world.problem.object_names, at_object(world.problem, state.q))


def q_of_pose(X: np.ndarray) -> np.ndarray:
    """The planar q (x, y, yaw) of a 4x4 base pose (its yaw about z; z, roll, pitch dropped)."""
    X = np.asarray(X, float)
    return np.array([X[0, 3], X[1, 3], math.atan2(X[1, 0], X[0, 0])])


def pose_of_q(q) -> np.ndarray:
    """The 4x4 base pose of a planar q (x, y, yaw), on the ground (z = 0)."""
    c, s = math.cos(q[2]), math.sin(q[2])
    X = np.eye(4)
    X[:2, :2] = [[c, -s], [s, c]]
    X[:2, 3] = [q[0], q[1]]
    return X


def pose6(q) -> np.ndarray:
    """The base pose of q as the six numbers (x, y, z, roll, pitch, yaw) = (x, y, 0, 0, 0, yaw): an observation's
    `ee_pose`, what the learned sampler's network reads (the numbers it was trained on, when q held all six)."""
    return np.array([q[0], q[1], 0.0, 0.0, 0.0, q[2]], float)


def migrate_q(q) -> np.ndarray:
    """Stored base configurations (one row or rows, (..., n)) as today's (..., 3) (x, y, yaw): the one place that
    reads what was written before q held three numbers. A row of six, (x, y, 0, 0, 0, yaw) (plan files' trajectory
    q and qd, datasets' state/q written then), keeps its x, y and yaw; a row of three is returned as it is.
    ValueError for any other width, or six numbers whose z, roll or pitch is not 0 (not a base pose)."""
    q = np.asarray(q, float)
    if q.ndim == 0 or q.shape[-1] not in (3, 6):
        raise ValueError(f"a base configuration has 3 numbers (x, y, yaw), or 6 as stored before "
                         f"(x, y, 0, 0, 0, yaw); got {q.shape[-1] if q.ndim else 'a scalar'}")
    if q.shape[-1] == 3:
        return q.copy()
    if np.any(q[..., 2:5] != 0.0):
        raise ValueError("six numbers whose z, roll or pitch is not 0: not a stored base pose (x, y, 0, 0, 0, yaw)")
    return q[..., [0, 1, 5]]
