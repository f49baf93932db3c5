"""Joint trajectories (`tamp.arm.joint_trajectory`) as files a robot driver reads: YAML whose segments are ROS 2
trajectory_msgs/JointTrajectory messages' fields, and CSV; both written and read back without ROS."""
from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import numpy as np

from .errors import UserError
from .arm.joint_trajectory import GripperCommand, JointLimits, LimitCheck, RobotTrajectory, Segment

FORMAT = "tamp-imagine joint trajectories 1"  # the YAML's `format`, checked when it is read back


def ros_time(t: float) -> dict:
    """Seconds as a builtin_interfaces Duration/Time mapping {sec, nanosec}."""
    ns = int(round(float(t) * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def from_ros_time(value: dict) -> float:
    """A {sec, nanosec} mapping as seconds."""
    return int(value["sec"]) + int(value["nanosec"]) * 1e-9


def _floats(v: np.ndarray) -> list[float]:
    return [round(float(x), 9) for x in v]


def to_document(traj: RobotTrajectory, limits: JointLimits, check: LimitCheck | None = None) -> dict:
    """The YAML document: each segment's `trajectory` is a trajectory_msgs/JointTrajectory message's fields
    (time_from_start counted from the plan's start, as `t_start` is)."""
    names = list(traj.joint_names)
    return {
        "format": FORMAT,
        "robot": limits.robot,
        "joint_names": names,
        "limits": {"position_min": _floats(limits.lower), "position_max": _floats(limits.upper),
                   "velocity_max": _floats(limits.velocity), "acceleration_max": _floats(limits.acceleration)},
        **({"limits_check": {"ok": check.ok, "violations": list(check.violations), "peaks": list(check.peaks)}}
           if check is not None else {}),
        "gripper_commands": [{"label": g.label, "width": round(g.width, 9), "duration": round(g.duration, 9),
                              "time_from_start": ros_time(g.t)} for g in traj.gripper],
        "segments": [{
            "label": s.label, "option": s.option, "t_start": round(float(s.t[0]), 9),
            "t_end": round(float(s.t[-1]), 9), "gripper_width": round(s.gripper, 9),
            "trajectory": {
                "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
                "joint_names": names,
                "points": [{"positions": _floats(q), "velocities": _floats(v), "accelerations": _floats(a),
                            "effort": [], "time_from_start": ros_time(t)}
                           for t, q, v, a in zip(s.t, s.q, s.qd, s.qdd)],
            }} for s in traj.segments],
    }


def from_document(doc: Any, where: str = "trajectory") -> RobotTrajectory:
    """A RobotTrajectory from `to_document`'s mapping; UserError naming the first field that does not fit."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise UserError(f"{where}: format: expected {FORMAT!r}")
    try:
        names = tuple(str(n) for n in doc["joint_names"])
        gripper = tuple(GripperCommand(from_ros_time(g["time_from_start"]), float(g["width"]), float(g["duration"]),
                                       str(g["label"])) for g in doc["gripper_commands"])
        segments = []
        for i, s in enumerate(doc["segments"]):
            msg = s["trajectory"]
            if tuple(msg["joint_names"]) != names:
                raise UserError(f"{where}: segments[{i}].trajectory.joint_names: not the document's joint_names")
            pts = msg["points"]
            t = np.array([from_ros_time(p["time_from_start"]) for p in pts])
            q, qd, qdd = (np.array([p[key] for p in pts], float) for key in ("positions", "velocities", "accelerations"))
            segments.append(Segment(str(s["label"]), str(s["option"]), t, q, qd, qdd, float(s["gripper_width"])))
    except (KeyError, TypeError, ValueError) as err:
        raise UserError(f"{where}: missing or malformed field ({err})") from None
    return RobotTrajectory(names, tuple(segments), gripper)


def to_yaml(traj: RobotTrajectory, limits: JointLimits, check: LimitCheck | None = None) -> str:
    """The YAML text (a comment line, then to_document)."""
    import yaml

    class Dumper(yaml.SafeDumper):
        def ignore_aliases(self, data: Any) -> bool:  # every message spells its joint names out
            return True

    head = "# A tamp-imagine plan as ROS 2 trajectory_msgs/JointTrajectory messages, one per arm motion (docs/robot_export.md)\n"
    return head + yaml.dump(to_document(traj, limits, check), Dumper=Dumper, sort_keys=False, default_flow_style=None,
                            width=120)


def read_yaml(path: str | Path) -> RobotTrajectory:
    """Read back a YAML file written by `write`."""
    import yaml

    try:
        return from_document(yaml.safe_load(Path(path).read_text()), str(path))
    except OSError as err:
        raise UserError(f"{path}: cannot read ({err.strerror})") from None
    except yaml.YAMLError as err:
        raise UserError(f"{path}: not valid YAML ({' '.join(str(err).split())})") from None


def csv_header(names: tuple[str, ...]) -> list[str]:
    """The CSV columns: kind (point | gripper), segment, label, absolute t, then per joint position, velocity and
    acceleration, then the gripper opening."""
    return (["kind", "segment", "label", "t"] + [f"pos_{n}" for n in names] + [f"vel_{n}" for n in names]
            + [f"acc_{n}" for n in names] + ["gripper_width", "duration"])


def to_csv(traj: RobotTrajectory) -> str:
    """One row per trajectory point and one per gripper command, in time order (a command before the motion
    that starts when it is given)."""
    rows = []
    blank = [""] * (3 * len(traj.joint_names))
    for g in traj.gripper:
        rows.append((g.t, 0, ["gripper", "", g.label, f"{g.t:.9f}", *blank, f"{g.width:.9f}", f"{g.duration:.9f}"]))
    for k, s in enumerate(traj.segments):
        for t, q, v, a in zip(s.t, s.q, s.qd, s.qdd):
            rows.append((t, 1, ["point", str(k), s.label, f"{t:.9f}", *(f"{x:.9f}" for x in (*q, *v, *a)),
                                f"{s.gripper:.9f}", ""]))
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(csv_header(traj.joint_names))
    writer.writerows(row for _, _, row in sorted(rows, key=lambda r: (r[0], r[1])))
    return out.getvalue()


def read_csv(path: str | Path) -> RobotTrajectory:
    """Read back a CSV file written by `write` (the options are not in it: a segment's option reads "")."""
    try:
        lines = list(csv.reader(io.StringIO(Path(path).read_text())))
    except OSError as err:
        raise UserError(f"{path}: cannot read ({err.strerror})") from None
    if not lines or lines[0][:4] != ["kind", "segment", "label", "t"]:
        raise UserError(f"{path}: line 1: expected the header kind,segment,label,t,pos_...")
    n = (len(lines[0]) - 6) // 3
    names = tuple(c.removeprefix("pos_") for c in lines[0][4:4 + n])
    if lines[0] != csv_header(names):
        raise UserError(f"{path}: line 1: expected the columns {','.join(csv_header(names))}")
    points: dict[int, list] = {}
    gripper = []
    for i, row in enumerate(lines[1:], start=2):
        try:
            if row[0] == "gripper":
                gripper.append(GripperCommand(float(row[3]), float(row[-2]), float(row[-1]), row[2]))
            elif row[0] == "point":
                points.setdefault(int(row[1]), []).append((row[2], [float(x) for x in row[3:4 + 3 * n]], float(row[-2])))
            else:
                raise ValueError(f"kind {row[0]!r}")
        except (IndexError, ValueError) as err:
            raise UserError(f"{path}: line {i}: malformed row ({err})") from None
    segments = []
    for k in sorted(points):
        label, gripper_width = points[k][0][0], points[k][0][2]
        a = np.array([p[1] for p in points[k]])
        segments.append(Segment(label, "", a[:, 0], a[:, 1:1 + n], a[:, 1 + n:1 + 2 * n], a[:, 1 + 2 * n:], gripper_width))
    return RobotTrajectory(names, tuple(segments), tuple(gripper))
