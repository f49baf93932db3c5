"""World-state and observation value objects: plain data, no Drake.

`WorldState` is what the planner reasons over; a domain's world (Domain.make_world) is the machinery that
evaluates it (FK, collisions, rendering). Poses are 4x4 homogeneous transforms in the world frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np


def _frozen_array(a, shape) -> np.ndarray:
    arr = np.array(a, dtype=float).reshape(shape)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class WorldState:
    """A robot configuration, the resting pose of every object by name, and what the robot holds.

    `q` is the robot's configuration, of any length (`joints` names its entries when the domain gives
    them). `object_poses[name]` is where the object rests. The held object (if any) is attached to the
    robot's `held_by` link and moves with it: its pose is X_world_link(q) @ `grasp`, where `grasp` is
    the object's pose in that link's frame. `gripper` is the gripper's opening (m) for a robot that has
    one, None for one that has none.
    """

    q: np.ndarray
    object_poses: Mapping[str, np.ndarray]
    gripper: float | None = None
    held: str | None = None
    grasp: np.ndarray | None = None
    held_by: str = "tool"
    joints: tuple[str, ...] = ()
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        q = _frozen_array(self.q, (-1,))
        object.__setattr__(self, "q", q)
        if self.joints and len(self.joints) != len(q):
            raise ValueError(f"{len(self.joints)} joint names for a configuration of {len(q)}")
        object.__setattr__(self, "joints", tuple(self.joints))
        if self.gripper is not None:
            object.__setattr__(self, "gripper", float(self.gripper))
        poses = {k: _frozen_array(v, (4, 4)) for k, v in self.object_poses.items()}
        object.__setattr__(self, "object_poses", poses)
        if self.held is not None:
            if self.held not in poses:
                raise ValueError(f"held object {self.held!r} is not in object_poses")
            if self.grasp is None:
                raise ValueError("a held object needs its grasp transform")
            object.__setattr__(self, "grasp", _frozen_array(self.grasp, (4, 4)))
        elif self.grasp is not None:
            raise ValueError("a grasp transform without a held object")

    def same_scene(self, other: "WorldState") -> bool:
        """Whether `other` has every object where this state has it and holds the same one the same way (the
        robot's configuration and gripper aside): what decides whether a motion collides."""
        if (self.held, self.held_by) != (other.held, other.held_by):
            return False
        if set(self.object_poses) != set(other.object_poses):
            return False
        if not (self.grasp is other.grasp or (self.grasp is not None and other.grasp is not None
                                              and np.array_equal(self.grasp, other.grasp))):
            return False
        return all(np.array_equal(X, other.object_poses[name]) for name, X in self.object_poses.items())

    def with_q(self, q: np.ndarray, gripper: float | None = None) -> "WorldState":
        """The same scene with the robot (and optionally the gripper) moved."""
        return replace(self, q=q, gripper=self.gripper if gripper is None else gripper, _cache={})

    def grasped(self, name: str, grasp: np.ndarray, gripper: float | None = None) -> "WorldState":
        """The object `name` is now held, at `grasp` (its pose in the holding link's frame)."""
        return replace(self, held=name, grasp=grasp, gripper=self.gripper if gripper is None else gripper, _cache={})

    def released(self, pose: np.ndarray, gripper: float | None = None) -> "WorldState":
        """The held object is let go and rests at `pose`."""
        if self.held is None:
            raise ValueError("nothing is held")
        poses = dict(self.object_poses)
        poses[self.held] = pose
        return replace(self, object_poses=poses, held=None, grasp=None,
                       gripper=self.gripper if gripper is None else gripper, _cache={})

ROOT_LABEL = "none"  # the previous label at the start of a task (every domain's label vocabulary begins with it)



def gripper_opening(gripper: float | None) -> float:
    """A gripper's opening as a number (m): a robot without a gripper (None) reads as closed, 0.0 (what a learned
    model's input and a dataset's column hold for it)."""
    return 0.0 if gripper is None else float(gripper)


@dataclass(frozen=True, eq=False)
class Observation:
    """What a learned sampler sees: a camera image and the robot's own state, no object poses."""

    image: np.ndarray  # uint8 (H, W, 3)
    ee_pose: np.ndarray  # (6,) TCP xyz (m) + roll, pitch, yaw (rad): the arm-agnostic input of a learned model
    gripper: float | None  # opening (m); None: a robot without a gripper (read as closed: `gripper_opening`)
    q: np.ndarray  # (dof,) joint angles (rad), one per joint of the robot description
    prev_label: str = ROOT_LABEL  # the sub-action label that led here (ROOT_LABEL at the start)
