"""The arm layer: the UR5 model and everything that moves it, used by the stacking domain.

    planner = MotionPlanner(world, seed=0)
    path = planner.plan(q_start, X_goal_or_q, state)      # JointPath, certified
    down = cartesian_path(world, path.goal, X_grasp, state) # straight tool line
    traj = time_parameterize(path.waypoints)              # Trajectory(t, q, qd)

`ur5` is the robot model (kinematics, limits, closed-form IK); `ArmWorld` is what the planner reads of
a domain's Drake world; joint-space search itself is `tamp.motion.plan_joint_path`. A second arm is a
new model module beside `ur5`, not a fork of the planner.
"""
from . import ur5
from .cartesian import cartesian_path
from .certify import certify_edge, certify_path
from .edges import edge_free_bisect
from .planner import MotionPlanner
from .timing import DEFAULT_AMAX, time_parameterize
from .world import ArmWorld

__all__ = [
    "ur5", "ArmWorld", "MotionPlanner", "cartesian_path", "certify_path", "certify_edge", "edge_free_bisect",
    "time_parameterize", "DEFAULT_AMAX",
]
