"""Motion for any robot: typed failures, joint paths, timed trajectories, and OMPL planning over plain callables.

    path = plan_joint_path(start, goals, state_free=free, edge_free=edge)   # JointPath
    traj: Trajectory                                                          # t, q, qd

No robot model lives here: the UR5 arm's planner (goals as TCP poses, Drake collision checks,
certification, Cartesian moves, timing at its limits) is `tamp.arm`; navigation plans its base with
the same OMPL seeding in its own domain package.
"""
from .core import (
    DEFAULT_MAX_CHECKS,
    CartesianPathError,
    GoalInCollision,
    JointPath,
    MotionError,
    NoIKSolution,
    PlanningTimeout,
    StartInCollision,
    path_length,
)
from .trajectory import Trajectory

# OMPL's names, imported on first use (`from tamp.motion import plan_joint_path` or `motion.seed_planning(...)`):
# a module that only names a failure or a budget (tamp.search, tamp.plan) loads no OMPL with it.
_OMPL_NAMES = ("PLANNERS", "PlannerOptions", "plan_joint_path", "seed_planning")


def __getattr__(name: str):
    if name in _OMPL_NAMES:
        from . import ompl_planner

        value = getattr(ompl_planner, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "plan_joint_path", "PlannerOptions", "seed_planning", "PLANNERS", "JointPath", "path_length", "Trajectory",
    "MotionError", "DEFAULT_MAX_CHECKS", "StartInCollision", "GoalInCollision", "NoIKSolution", "PlanningTimeout",
    "CartesianPathError",
]
