"""tamp.robot_export: --trajectory-out writes the checked trajectory (the suffix picks YAML or CSV, none writes
both), writes nothing over a limit (one line per violation), and refuses a robot that is not the UR5."""
import subprocess
import sys
from pathlib import Path

import pytest

from tamp import robot_export as rx
from tamp import trajectory_files as tf
from tamp.cli import UserError

from .arm.test_joint_trajectory import UR5, UR5_NAMES, too_fast_plan

ROOT = Path(__file__).resolve().parents[2]


def test_nothing_is_written_over_a_limit_and_each_violation_is_one_line(tmp_path, capsys):
    assert not rx.report(tmp_path / "fast.yaml", too_fast_plan(), UR5)
    assert not (tmp_path / "fast.yaml").exists()
    err = capsys.readouterr().err.splitlines()
    assert err and all(line.startswith(f"error: --trajectory-out {tmp_path / 'fast.yaml'}: not written: ")
                       for line in err)
    assert any("velocity of wrist_3_joint" in line for line in err)


def test_output_paths_follow_the_suffix():
    assert rx.output_paths(Path("a/run.csv")) == [Path("a/run.csv")]
    assert rx.output_paths(Path("run.yml")) == [Path("run.yml")]
    assert rx.output_paths(Path("run")) == [Path("run.yaml"), Path("run.csv")]
    with pytest.raises(UserError, match=r"--trajectory-out run.txt: expected a .yaml, .yml or .csv file"):
        rx.output_paths(Path("run.txt"))


def test_solve_writes_the_trajectory_and_refuses_a_bad_suffix_before_planning(tmp_path):
    def cli(*args):
        return subprocess.run([sys.executable, "-m", "tamp.solve", "stack_obstacle", "--sampler", "geometric", "--seed",
                               "3", "--verify", "kinematic", *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                              timeout=240)

    r = cli("--trajectory-out", tmp_path / "run.txt")
    assert r.returncode == 2 and "plan time" not in r.stdout and r.stderr.count("\n") == 1, r.stdout + r.stderr
    r = cli("--trajectory-out", tmp_path / "run")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "within the UR5's limits: peak position" in r.stdout and f"wrote {tmp_path / 'run.csv'}" in r.stdout
    assert tf.read_yaml(tmp_path / "run.yaml").joint_names == UR5_NAMES


def test_navigation_plans_do_not_export_as_arm_trajectories():
    r = subprocess.run([sys.executable, "-m", "tamp.solve", "navigate", "--sampler", "geometric", "--trajectory-out",
                        "x.yaml"], cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert r.returncode == 2 and r.stderr.startswith("error: --trajectory-out: the 'navigate' domain's robot is not")
