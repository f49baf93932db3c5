"""tamp.trajectory_files: joint trajectories as YAML (ROS 2 JointTrajectory messages' fields) and CSV, read back
as written, without ROS."""
import numpy as np
import pytest

from tamp.arm import joint_trajectory as jt
from tamp.arm import ur5
from tamp import trajectory_files as tf
from tamp.problem import load_problem
from tamp.solver import solve

UR5 = jt.JointLimits.of(ur5.DESCRIPTION)
UR5_NAMES = UR5.names


@pytest.fixture(scope="module")
def plan():
    result = solve(load_problem("stack_obstacle", seed=3), "geometric", seed=3)
    assert result.success, result.reason
    return result.plan


def test_yaml_and_csv_read_back_as_written(plan, tmp_path):
    traj = jt.from_plan(plan, UR5.names)
    (tmp_path / "plan.yaml").write_text(tf.to_yaml(traj, UR5, jt.check_limits(traj, UR5)))
    (tmp_path / "plan.csv").write_text(tf.to_csv(traj))
    for back in (tf.read_yaml(tmp_path / "plan.yaml"), tf.read_csv(tmp_path / "plan.csv")):
        assert back.joint_names == UR5_NAMES and len(back.segments) == len(traj.segments)
        for a, b in zip(traj.segments, back.segments):
            assert a.label == b.label and a.gripper == pytest.approx(b.gripper)
            for x, y in ((a.t, b.t), (a.q, b.q), (a.qd, b.qd), (a.qdd, b.qdd)):
                assert x.shape == y.shape and np.allclose(x, y, atol=2e-9)
        assert [(g.label, g.width) for g in back.gripper] == [(g.label, g.width) for g in traj.gripper]
        assert np.allclose([g.t for g in back.gripper], [g.t for g in traj.gripper], atol=1e-9)


def test_the_yaml_holds_ros2_joint_trajectory_messages(plan, tmp_path):
    import yaml

    traj = jt.from_plan(plan, UR5.names)
    text = tf.to_yaml(traj, UR5, jt.check_limits(traj, UR5))
    assert "&id" not in text  # no YAML aliases: every message spells its joint names out
    doc = yaml.safe_load(text)
    assert doc["format"] == tf.FORMAT and doc["joint_names"] == list(UR5_NAMES) and doc["limits_check"]["ok"]
    last = -1.0
    for seg in doc["segments"]:
        msg = seg["trajectory"]
        assert set(msg) == {"header", "joint_names", "points"} and msg["joint_names"] == list(UR5_NAMES)
        assert msg["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
        for p in msg["points"]:
            assert set(p) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
            assert len(p["positions"]) == len(p["velocities"]) == len(p["accelerations"]) == 6
            d = p["time_from_start"]
            assert set(d) == {"sec", "nanosec"} and 0 <= d["nanosec"] < 10 ** 9
            t = d["sec"] + d["nanosec"] * 1e-9
            assert t >= last - 1e-9
            last = t
        assert seg["t_start"] == pytest.approx(msg["points"][0]["time_from_start"]["sec"]
                                               + msg["points"][0]["time_from_start"]["nanosec"] * 1e-9, abs=1e-9)
