"""`ArmWorld`: what the arm's planner, edge checks, certification and Cartesian moves read of a domain's world."""
from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from ..robot import RobotDescription


class ArmWorld(Protocol):
    """A Drake scene with an arm (e.g. the stacking domain's World): what the joint-space planner, edge checks,
    certification and Cartesian paths read of it; every size comes from `robot_description`."""

    robot_description: RobotDescription  # joint names and limits, kinematics, gripper
    plant: Any  # MultibodyPlant
    diagram: Any  # the RobotDiagram holding plant and scene graph
    checker: Any  # SceneGraphCollisionChecker
    edge_step: float  # rad between checked configurations of an edge

    def fk(self, q: np.ndarray) -> np.ndarray: ...

    def ik(self, X_world_tcp: np.ndarray, q_near: np.ndarray | None = None) -> list[np.ndarray]: ...

    def positions(self, q: np.ndarray, state: Any) -> np.ndarray: ...

    def collision_free(self, q: np.ndarray, state: Any) -> bool: ...

    def edge_collision_free(self, q1: np.ndarray, q2: np.ndarray, state: Any) -> bool: ...
