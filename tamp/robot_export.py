"""--trajectory-out (tamp.solve, tamp.verify): the chosen plan for a robot driver, one timed joint trajectory per
arm motion and the gripper commands (`tamp.arm.joint_trajectory`), checked against the robot's joint limits and written
as ROS 2 JointTrajectory-shaped YAML and/or CSV (`tamp.trajectory_files`); docs/robot_export.md shows how to send
it with ur_rtde or a ROS 2 joint-trajectory controller."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import UserError
from .fileio import write_text_atomic

if TYPE_CHECKING:  # the trajectory and its files are imported only when a plan is exported (tamp.arm: Drake)
    from .arm.joint_trajectory import JointLimits, LimitCheck, RobotTrajectory

SUFFIXES = {".yaml": "yaml", ".yml": "yaml", ".csv": "csv"}
FLAG = "--trajectory-out"


def add_argument(ap: Any) -> None:
    """The --trajectory-out flag of tamp.solve and tamp.verify."""
    ap.add_argument(FLAG, type=Path, metavar="FILE", help="write the plan for a robot driver: one timed joint "
                    "trajectory per arm motion (ROS 2 JointTrajectory-shaped) and the gripper commands, checked "
                    "against the robot's joint limits; FILE.yaml or FILE.csv, or FILE without a suffix for both "
                    "(docs/robot_export.md)")


def output_paths(path: Path) -> list[Path]:
    """The files --trajectory-out writes: the one its suffix names, or FILE.yaml and FILE.csv without one."""
    if path.suffix in SUFFIXES:
        return [path]
    if path.suffix:
        raise UserError(f"{FLAG} {path}: expected a .yaml, .yml or .csv file, or a name without a suffix for both")
    return [path.with_name(path.name + ".yaml"), path.with_name(path.name + ".csv")]


def check_world(world: Any) -> JointLimits:
    """The joint limits of the world's arm (its `robot_description`), which its trajectory is checked against; a
    world without an arm is refused before planning (one line)."""
    robot = getattr(world, "robot_description", None)
    if robot is None:
        domain = getattr(getattr(world, "problem", None), "domain", "this")
        raise UserError(f"{FLAG}: the {domain!r} domain's robot is not an arm with a robot description; only an "
                        "arm's plans export as joint trajectories")
    from .arm.joint_trajectory import JointLimits

    return JointLimits.of(robot)


def write(path: Path, plan: Any, limits: JointLimits) -> tuple[list[Path], LimitCheck, RobotTrajectory]:
    """Check the plan's trajectory against the limits and, when it is within them, write it (atomically);
    returns (files written, the check, the trajectory). Nothing is written over a limit."""
    from .arm.joint_trajectory import check_limits, from_plan
    from .trajectory_files import to_csv, to_yaml

    traj = from_plan(plan, limits.names)
    check = check_limits(traj, limits)
    written = []
    if check.ok:
        for out in output_paths(path):
            text = to_yaml(traj, limits, check) if SUFFIXES[out.suffix] == "yaml" else to_csv(traj)
            written.append(write_text_atomic(out, text))
    return written, check, traj


def report(path: Path, plan: Any, limits: JointLimits) -> bool:
    """--trajectory-out for the command line: write, print the margins and the files (or each violation on
    stderr, one line each); whether it was written."""
    import sys

    written, check, traj = write(path, plan, limits)
    if not check.ok:
        for line in check.violations:
            print(f"error: {FLAG} {path}: not written: {line}", file=sys.stderr)
        return False
    print(f"trajectory: {len(traj.segments)} arm motions, {len(traj.gripper)} gripper commands, "
          f"{traj.duration:.2f} s; within the {limits.robot}'s limits: {'; '.join(check.peaks)}")
    for out in written:
        print(f"wrote {out}")
    return True
