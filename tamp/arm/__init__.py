"""The arm layer: the arms (their robot descriptions) and everything that moves them, used by the stacking domain.

    planner = MotionPlanner(world, seed=0)
    path = planner.plan(q_start, X_goal_or_q, state)      # JointPath, certified
    down = cartesian_path(world, path.goal, X_grasp, state) # straight tool line
    robot = world.robot_description
    traj = time_parameterize(path.waypoints, robot.max_velocity, robot.max_acceleration)  # Trajectory(t, q, qd)

`ur5` and `panda` are arm modules, each with its `DESCRIPTION` (`tamp.robot.RobotDescription`: joints, limits,
model file, gripper, IK); `tamp.robot.robot_description(name)` finds one by name. `ArmWorld` is what the planner reads
of a domain's Drake world; joint-space search itself is `tamp.motion.plan_joint_path`. Every size the planner,
certification and timing use comes from the world's robot description.
"""
from .cartesian import cartesian_path
from .certify import certify_edge, certify_path
from .edges import edge_free_bisect
from .planner import MotionPlanner
from .timing import time_parameterize
from .world import ArmWorld

__all__ = [
    "ArmWorld", "MotionPlanner", "cartesian_path", "certify_path", "certify_edge", "edge_free_bisect",
    "time_parameterize",
]
