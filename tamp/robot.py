"""`RobotDescription`: what the core reads of a robot arm (its joints and their limits, its tool, its gripper, its
model file and its kinematics), so that planning, timing, certification, the physics check, the dataset store and
the trajectory export take their sizes from it instead of from one arm's constants.

An arm module (`tamp.arm.ur5`, `tamp.arm.panda`) builds one; `robot_description(name)` finds it by name. Plain data
plus the two kinematics callables; no Drake.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

PLAN_ACCELERATION = 3.0  # rad/s^2: what every arm's plans are timed at, within its own published limits
ForwardFn = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (q, X_world_base) -> X_world_tcp (4x4)
InverseFn = Callable[..., "list[np.ndarray]"]  # (X_world_tcp, X_world_base, q_near=None) -> solutions in limits


def _frozen(values, n: int | None = None) -> np.ndarray:
    a = np.array(values, dtype=float).reshape(-1)
    if n is not None and len(a) == 1:
        a = np.full(n, a[0])
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class Gripper:
    """A parallel-jaw gripper: its full opening (m), its finger joints (prismatic, each at half the opening) and
    the bodies of its fingers (the physics check gives them pad friction)."""

    max_opening: float
    finger_joints: tuple[str, ...]
    finger_bodies: tuple[str, ...]
    finger_force: float = 40.0  # N: the finger actuators' effort limit in the physics check


@dataclass(frozen=True, eq=False)
class RobotDescription:
    """One arm: its joints (names, position, velocity, acceleration and effort limits, jerk where published), its
    model file with the base link and TCP frame, its gripper, the physics check's joint gains, its kinematics, and
    where a problem's objects may stand around its base (its reach band and its base's keep-out).

    `forward(q, X_world_base)` is the TCP pose in the world for a base link at `X_world_base`;
    `inverse(X_world_tcp, X_world_base, q_near=None)` every distinct solution within the limits (each moved to its
    alias nearest `q_near` where joints turn more than once). Arrays are read-only.
    """

    name: str
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_effort: np.ndarray
    model_file: Path
    base_link: str
    tcp_frame: str
    forward: ForwardFn = field(repr=False)
    inverse: InverseFn = field(repr=False)
    gripper: Gripper | None = None
    max_jerk: np.ndarray | None = None
    gains: tuple[np.ndarray, np.ndarray] | None = None  # (kp, kd) per joint: the physics check's PD tracking
    home: np.ndarray | None = None  # a configuration clear of the work surface (the default start)
    ik_solutions: int = 8  # how many distinct IK solutions a pose has at most (the planner's goal count)
    # Where a problem's objects may stand, measured from the base link's position: `reach` the band of horizontal
    # distances from the base's vertical axis that the TCP works at top-down near the base's height (a block must
    # lie in it), and the base's keep-out, a vertical cylinder of `base_radius` about that axis spanning `base_z`
    # above the base link's frame (no object may overlap it). The defaults check nothing.
    reach: tuple[float, float] = (0.0, math.inf)
    base_radius: float = 0.0
    base_z: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        for name in ("lower", "upper", "max_velocity", "max_acceleration", "max_effort"):
            arr = _frozen(getattr(self, name), n)
            if len(arr) != n:
                raise ValueError(f"{self.name}: {name} has {len(arr)} values for {n} joints")
            object.__setattr__(self, name, arr)
        if self.max_jerk is not None:
            object.__setattr__(self, "max_jerk", _frozen(self.max_jerk, n))
        if self.gains is not None:
            object.__setattr__(self, "gains", (_frozen(self.gains[0], n), _frozen(self.gains[1], n)))
        if self.home is not None:
            object.__setattr__(self, "home", _frozen(self.home, n))
        if np.any(self.lower > self.upper):
            raise ValueError(f"{self.name}: a lower joint limit is above its upper one")
        for name, least in (("reach", 0.0), ("base_z", -math.inf)):
            lo, hi = (float(v) for v in getattr(self, name))
            if not least <= lo <= hi:
                raise ValueError(f"{self.name}: {name} ({lo:g}, {hi:g}) is not a range (low <= high"
                                 f"{', both >= 0' if least == 0.0 else ''})")
            object.__setattr__(self, name, (lo, hi))
        object.__setattr__(self, "base_radius", float(self.base_radius))
        if not self.base_radius >= 0.0:
            raise ValueError(f"{self.name}: base_radius {self.base_radius:g} is below 0")

    @property
    def dof(self) -> int:
        """The number of arm joints (the length of q)."""
        return len(self.joint_names)

    def within_limits(self, q: np.ndarray) -> bool:
        """Whether every joint of q is inside its position limits."""
        q = np.asarray(q, float)
        return bool(q.shape == (self.dof,) and np.all(q >= self.lower) and np.all(q <= self.upper))


# The arms this library ships, by the name a problem file's `robot: {model: NAME}` gives: each a module of
# tamp.arm with a `DESCRIPTION`, imported only when a problem names it (loading a problem imports no arm).
ARMS = {"panda": "tamp.arm.panda", "ur5": "tamp.arm.ur5"}
DEFAULT_ARM = "ur5"
_REGISTERED: dict[str, RobotDescription] = {}  # a user's own arms (register_robot)


def register_robot(name: str, robot: RobotDescription) -> None:
    """Make a user's own arm (e.g. `tamp.arm.urdf_arm.description_from_urdf`) known by `name` to problem files'
    `robot: {model: NAME}` and `load_problem(..., robot=NAME)`; a shipped arm's name cannot be taken."""
    from .errors import ParameterError

    if str(name).lower() in ARMS:
        raise ParameterError("robot", f"{name!r} is a shipped arm's name; register yours under another")
    _REGISTERED[str(name).lower()] = robot


def robot_description(name: str) -> RobotDescription:
    """The arm called `name` (case-insensitive): a shipped one ("ur5", "panda") or one `register_robot` made known;
    a ParameterError("robot") otherwise."""
    import importlib

    from .errors import ParameterError

    key = str(name).lower()
    if key in _REGISTERED:
        return _REGISTERED[key]
    if key not in ARMS:
        known = ", ".join(sorted(ARMS)) + (f" (registered: {', '.join(sorted(_REGISTERED))})" if _REGISTERED else "")
        raise ParameterError("robot", f"unknown robot {name!r}; the shipped arms are {known}")
    return importlib.import_module(ARMS[key]).DESCRIPTION
