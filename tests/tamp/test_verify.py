"""Saved scenes and plans: tamp.solve --scene-out writes the sampled scene as an explicit problem file,
and python -m tamp.verify replays a saved plan on it (0 verified, 1 failed with the reason, 2 bad input)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from tamp.cli import UserError
from tamp.problem import load_problem
from tamp.verify import main as verify_main

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "problems" / "stack_obstacle.yaml"


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    d = tmp_path_factory.mktemp("saved")
    r = subprocess.run([sys.executable, "-m", "tamp.solve", str(DEFAULT), "--sampler", "geometric", "--seed", "3",
                        "--verify", "kinematic", "--scene-out", str(d / "scene.yaml"), "--json", str(d / "plan.json")],
                       cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stdout + r.stderr
    return d


def test_the_scene_file_is_the_sampled_scene(saved):
    sampled, scene = load_problem(DEFAULT, seed=3), load_problem(saved / "scene.yaml", seed=99)
    assert [(b.name, b.size) for b in scene.blocks] == [(b.name, b.size) for b in sampled.blocks]
    for a, b in zip(scene.blocks + scene.obstacles, sampled.blocks + sampled.obstacles):
        assert np.allclose(a.position, b.position, atol=1e-9) and abs(a.yaw - b.yaw) < 1e-9
    assert np.allclose(scene.start_q, sampled.start_q) and scene.goal == sampled.goal
    assert np.allclose(scene.camera.target, sampled.camera.target) and abs(scene.camera.pitch - sampled.camera.pitch) < 1e-9


def test_a_saved_plan_replays_in_physics_and_fails_when_its_support_is_moved(saved, tmp_path, capsys):
    assert verify_main([str(saved / "scene.yaml"), str(saved / "plan.json"), "--json", str(tmp_path / "v.json")]) == 0
    assert "VERIFIED (physics)" in capsys.readouterr().out
    assert json.loads((tmp_path / "v.json").read_text())["verification"]["verdict"] == "verified"
    # the scene edited by hand: the plan's support block 3 cm to the side
    plan = json.loads((saved / "plan.json").read_text())
    target = next(s["option"] for s in plan["plan"] if s["option"].startswith("place")).split("on=")[1].rstrip(")")
    data = yaml.safe_load((saved / "scene.yaml").read_text())
    block = next(b for b in data["blocks"] if b["name"] == target)
    block["position"][0] += 0.03
    edited = tmp_path / "edited.yaml"
    edited.write_text(yaml.safe_dump(data))
    with pytest.raises(UserError, match="--allow-other-scene"):  # another scene: refused unless asked for
        verify_main([str(edited), str(saved / "plan.json")])
    assert verify_main([str(edited), str(saved / "plan.json"), "--allow-other-scene"]) == 1
    out = capsys.readouterr().out
    assert "FAILED (physics)" in out and "toppled" in out, out
    assert verify_main([str(edited), str(saved / "plan.json"), "--verify", "kinematic", "--allow-other-scene"]) == 1
    assert "centre of mass" in capsys.readouterr().out


def test_bad_plans_are_bad_input(saved, tmp_path):
    text = (saved / "plan.json").read_text()
    (tmp_path / "cut.json").write_text(text[: len(text) // 2])
    with pytest.raises(UserError, match="not valid JSON"):
        verify_main([str(saved / "scene.yaml"), str(tmp_path / "cut.json")])
    doc = json.loads(text)
    for step in doc["plan"]:
        step["trajectory"]["q"] = [q[:5] for q in step["trajectory"]["q"]]  # a five-joint robot's plan
    (tmp_path / "five.json").write_text(json.dumps(doc))
    with pytest.raises(UserError, match="6 joints"):
        verify_main([str(saved / "scene.yaml"), str(tmp_path / "five.json")])
    r = subprocess.run([sys.executable, "-m", "tamp.verify", str(saved / "scene.yaml"), str(tmp_path / "cut.json")],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def run_verify(*args):
    return subprocess.run([sys.executable, "-m", "tamp.verify", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=240)


def test_a_plan_of_another_scene_is_refused_in_one_line_unless_asked_for(saved, tmp_path):
    other = tmp_path / "seed4.yaml"  # the same problem file's scene at another seed: same objects, other poses
    r = subprocess.run([sys.executable, "-m", "tamp.solve", str(DEFAULT), "--seed", "4", "--sampler", "geometric",
                        "--iterations", "1", "--verify", "kinematic", "--scene-out", str(other)], cwd=ROOT,
                       capture_output=True, text=True, timeout=240)
    assert other.is_file(), r.stdout + r.stderr
    plan = saved / "plan.json"
    r = run_verify(other, plan, "--verify", "kinematic")
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.splitlines()) == 1, r.stdout + r.stderr
    line = r.stderr
    assert line.startswith(f"error: {plan}: scene: a plan of stack_obstacle at seed 3 (sha256:") and "Traceback" not in line
    assert f"not of {other} (sha256:" in line and "--allow-other-scene" in line
    r = run_verify(other, plan, "--verify", "kinematic", "--allow-other-scene")
    assert r.returncode == 1 and "FAILED (kinematic)" in r.stdout, r.stdout + r.stderr
    assert r.stderr.startswith("warning: --allow-other-scene: replaying") and len(r.stderr.splitlines()) == 1


def test_the_plan_records_its_scene_and_its_own_scene_replays_unwarned(saved, capsys):
    doc = json.loads((saved / "plan.json").read_text())
    assert doc["scene"]["hash"].startswith("sha256:") and doc["scene"]["seed"] == 3
    assert doc["scene"]["objects"] == ["red", "blue", "yellow", "green", "obstacle"]
    for scene in (saved / "scene.yaml", DEFAULT):  # the scene file, and the problem file at the plan's seed
        assert verify_main([str(scene), str(saved / "plan.json"), "--verify", "kinematic"]) == 0
        assert capsys.readouterr().err == ""


def test_an_old_plan_without_a_scene_replays_with_a_one_line_warning(saved, tmp_path, capsys):
    doc = json.loads((saved / "plan.json").read_text())
    del doc["scene"]
    for step in doc["plan"]:  # as old files were: no velocities, names or start times
        for key in ("qd", "joint_names", "t_start"):
            del step["trajectory"][key]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(doc))
    assert verify_main([str(saved / "scene.yaml"), str(old), "--verify", "kinematic"]) == 0
    err = capsys.readouterr().err
    assert err == f"warning: {old} records no scene (a plan file from before scene hashes): replaying it on " \
                  f"{saved / 'scene.yaml'} unchecked\n"


def test_a_plan_file_round_trips_exactly_and_exports_as_the_plan_it_was_written_from(saved, tmp_path):
    """The JSON keeps every trajectory sample as planned (t, q, qd), so the limits checked on a replayed file are
    the planned ones: tamp-verify --trajectory-out writes what tamp-solve --trajectory-out writes (it refused
    a plan at 3.004 rad/s^2 recomputed from times rounded to 0.1 ms)."""
    from tamp.arm import joint_trajectory as jt
    from tamp.arm import ur5
    from tamp.verify import plan_from_json

    UR5 = jt.JointLimits.of(ur5.DESCRIPTION)

    problem = load_problem(saved / "scene.yaml")
    planned = __import__("tamp.solver", fromlist=["solve"]).solve(problem, "geometric", seed=3).plan
    read = plan_from_json(json.loads((saved / "plan.json").read_text()), problem, 6)
    assert len(read.steps) == len(planned.steps)
    for a, b in zip(read.steps, planned.steps):
        assert np.array_equal(a.trajectory.t, b.trajectory.t) and np.array_equal(a.trajectory.q, b.trajectory.q)
        assert np.array_equal(a.trajectory.qd, b.trajectory.qd)
    assert (jt.check_limits(jt.from_plan(read, UR5.names), UR5)
            == jt.check_limits(jt.from_plan(planned, UR5.names), UR5))
    out = tmp_path / "traj.csv"
    assert verify_main([str(saved / "scene.yaml"), str(saved / "plan.json"), "--verify", "kinematic",
                        "--trajectory-out", str(out)]) == 0
    assert out.is_file() and out.stat().st_size > 0
