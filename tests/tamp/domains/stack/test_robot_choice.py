"""Choosing the arm: a problem file's `robot: {model, base}` picks it and places it, a start configuration of the
wrong length or an unknown arm is one ProblemError line naming the key, `load_problem(robot=...)` swaps the arm,
the Panda plans and is verified in physics, and no module outside an arm's own compares a robot's name."""
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tamp.problem import load_problem
from tamp.solver import solve
from tamp.yaml_read import ProblemError

ROOT = Path(__file__).resolve().parents[4]


def scene(robot: str) -> str:
    return (ROOT / "problems/stack_obstacle.yaml").read_text().replace(
        "robot:\n  start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]\n  start_q_jitter: 0.25\n  start_gripper: 0.085\n",
        robot)


def test_a_problem_names_its_arm_and_its_base(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(scene("robot:\n  model: panda\n  base: [0.1, 0.0, 0.0, 0.5]\n"))
    p = load_problem(path)
    assert p.robot == "panda" and len(p.start_q) == 7 and p.start_gripper == 0.08  # its home, its hand open
    base = np.array(p.robot_base)
    assert np.allclose(base[:3, 3], [0.1, 0.0, 0.0]) and np.isclose(np.arctan2(base[1, 0], base[0, 0]), 0.5)


@pytest.mark.parametrize("robot, words", [
    ("robot:\n  model: kuka\n", r"robot.model: unknown robot 'kuka'; the shipped arms are panda, ur5"),
    ("robot:\n  model: panda\n  start_q: [0, 0, 0, 0, 0, 0]\n", r"robot.start_q: expected a list of 7 numbers"),
    ("robot:\n  model: panda\n  start_gripper: 0.085\n", r"robot.start_gripper: .*0.08"),
])
def test_a_bad_robot_section_is_one_line_naming_the_key(tmp_path, robot, words):
    path = tmp_path / "p.yaml"
    path.write_text(scene(robot))
    with pytest.raises(ProblemError, match=words) as err:
        load_problem(path)
    assert "\n" not in str(err.value)


def test_an_arm_left_without_a_start_starts_at_its_home(tmp_path):
    from tamp.arm import ur5

    path = tmp_path / "p.yaml"
    path.write_text(scene("robot:\n  start_gripper: 0.085\n"))
    assert load_problem(path).start_q == tuple(ur5.DESCRIPTION.home)


def test_load_problem_swaps_the_arm_and_the_start_follows_it():
    p = load_problem("stack_obstacle", robot="panda")
    assert p.robot == "panda" and len(p.start_q) == 7
    same = load_problem("stack_obstacle", robot="ur5")
    assert same.start_q == load_problem("stack_obstacle").start_q  # the same arm keeps the file's start


def test_the_panda_plans_and_is_verified_in_physics():
    problem = load_problem("stack_panda", seed=1)
    result = solve(problem, "geometric", seed=1, verify="physics")
    assert result.success and result.verification["kind"] == "physics", result.reason
    assert all(len(s.waypoints[0]) == 7 and s.gripper <= 0.08 for s in result.plan.steps)


def test_the_command_line_takes_an_arm():
    r = subprocess.run([sys.executable, "-m", "tamp.solve", "stack_obstacle", "--robot", "panda", "--sampler",
                        "geometric", "--verify", "kinematic", "--quiet"], cwd=ROOT, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0 and "SUCCESS" in r.stdout, r.stdout + r.stderr


ARM_MODULES = {"tamp/arm/ur5.py", "tamp/arm/panda.py", "tamp/robot.py"}
NAME_TEST = re.compile(r"""(==|!=)\s*["'](ur5|panda)["']|["'](ur5|panda)["']\s*(==|!=)|\bin\s*\(\s*["'](ur5|panda)["']""",
                       re.IGNORECASE)


def test_no_module_outside_an_arms_own_tests_a_robot_name():
    found = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in sorted((ROOT / "tamp").rglob("*.py"))
             if str(p.relative_to(ROOT)) not in ARM_MODULES for m in NAME_TEST.finditer(p.read_text())]
    assert not found, found
    assert NAME_TEST.search('if robot == "panda":') and NAME_TEST.search("if 'UR5' != name")


def test_only_the_arm_layer_imports_an_arm_module():
    pattern = re.compile(r"from \.+arm\.(ur5|panda) import|from \.+arm import (ur5|panda)|tamp\.arm\.(ur5|panda)\b")
    found = [str(p.relative_to(ROOT)) for p in sorted((ROOT / "tamp").rglob("*.py"))
             if not str(p.relative_to(ROOT)).startswith("tamp/arm/") and str(p.relative_to(ROOT)) != "tamp/robot.py"
             and pattern.search(p.read_text())]
    assert not found, found


def test_an_at_pose_goal_out_of_reach_names_the_problems_arm(tmp_path):
    path = tmp_path / "p.yaml"
    text = scene("robot:\n  model: panda\n  base: [0.3, 0.0, 0.0, 0.0]\n")
    path.write_text(text.replace("goal:\n  any_stack: 2\n",
                                 "goal:\n  at_pose:\n    - {object: red, position: [-0.58, 0.55, 0.025], yaw: 0}\n"))
    with pytest.raises(ProblemError, match=r"out of reach of the Panda \((0\.\d+|1\.\d+) m from the base\)"):
        load_problem(path)


def moved_panda(tmp_path, blocks: str, base: str = "[-0.6, 0.0, 0.0, 0.0]", obstacles: str = "") -> Path:
    """A Panda whose base stands 0.6 m out along -x on a table that runs past it, and the given blocks."""
    path = tmp_path / "p.yaml"
    path.write_text(f"robot:\n  model: panda\n  base: {base}\n"
                    "table:\n  size: [1.6, 1.2, 0.05]\n  center_xy: [-0.6, 0.0]\n"
                    f"blocks:\n{blocks}{obstacles}goal:\n  on: [red, blue]\n")
    return path


def test_a_block_in_reach_of_the_moved_base_loads_where_the_origin_is_out_of_reach(tmp_path):
    """The reach band is the arm's own (the Panda's 0.25-0.805 m) about its base: 0.43 m from the moved base, 1.01 m
    from the origin."""
    blocks = "  - {name: red, position: [-1.0, 0.15]}\n  - {name: blue, position: [-1.0, -0.15]}\n"
    p = load_problem(moved_panda(tmp_path, blocks))
    assert p.robot == "panda" and [b.position[:2] for b in p.blocks] == [(-1.0, 0.15), (-1.0, -0.15)]
    with pytest.raises(ProblemError, match=r"blocks\[0\]\.position: block 'red' is out of reach of the Panda "
                                           r"\(1\.01 m from the base; reachable 0\.25-0\.805 m\)$"):
        load_problem(moved_panda(tmp_path, blocks, base="[0.0, 0.0, 0.0, 0.0]"))


def test_a_block_out_of_reach_of_the_moved_base_is_one_line_naming_the_panda(tmp_path):
    """0.43 m from the origin (in the UR5's band there) but 0.85 m from the moved Panda base."""
    blocks = "  - {name: red, position: [-1.0, 0.15]}\n  - {name: blue, position: [0.15, 0.4]}\n"
    with pytest.raises(ProblemError) as err:
        load_problem(moved_panda(tmp_path, blocks))
    assert "\n" not in str(err.value) and err.value.field == "blocks[1].position"
    assert err.value.message == ("block 'blue' is out of reach of the Panda (0.85 m from the base; reachable "
                                 "0.25-0.805 m)")


def test_the_base_keep_out_is_the_arms_own_about_its_base(tmp_path):
    """An obstacle 0.11 m from the moved base: clear of the UR5's 0.075 m cylinder, inside the Panda's 0.155 m."""
    blocks = "  - {name: red, position: [-1.0, 0.15]}\n  - {name: blue, position: [-1.0, -0.15]}\n"
    box = "obstacles:\n  - {name: box, size: [0.08, 0.08, 0.1], position: [-0.6, 0.15]}\n"
    with pytest.raises(ProblemError) as err:
        load_problem(moved_panda(tmp_path, blocks, obstacles=box))
    assert err.value.message == ("obstacle 'box' overlaps the Panda base (a cylinder of radius 0.155 m at (-0.6, 0), "
                                 "z 0..0.14)")
    load_problem(moved_panda(tmp_path, blocks, obstacles=box.replace("[-0.6, 0.15]", "[-0.6, 0.2]")))  # 0.16 m: clear


def test_blocks_drawn_in_an_area_stay_in_the_reach_band_about_the_moved_base(tmp_path):
    blocks = ("  size: 0.05\n  colors: [red, blue, green, yellow]\n"
              "  area: {x: [-1.35, 0.15], y: [-0.55, 0.55]}\n")
    for seed in range(5):
        p = load_problem(moved_panda(tmp_path, blocks), seed=seed)
        assert all(0.25 <= np.hypot(b.position[0] + 0.6, b.position[1]) <= 0.805 for b in p.blocks)
