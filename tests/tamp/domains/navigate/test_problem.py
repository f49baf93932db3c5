"""The navigation schema: seeded sampling, a valid yard, and one-line errors for bad input."""
import math
import subprocess
import sys
from pathlib import Path

import pytest

from tamp.domains.navigate.types import NavProblem
from tamp.problem import ProblemError, load_problem, problem_from_dict

from .conftest import nav_data, write_yaml

ROOT = Path(__file__).resolve().parents[4]
FILE = ROOT / "problems" / "navigate.yaml"


def test_the_shipped_file_samples_a_fresh_yard_per_seed_and_the_same_yard_per_seed():
    a, b, c = load_problem(FILE, seed=1), load_problem(FILE, seed=1), load_problem(FILE, seed=2)
    assert isinstance(a, NavProblem) and a.domain == "navigate"
    assert a.object_names == ("barrel", "barricade", "pylon", "block") and a.goal.investigate == "barrel"
    assert (a.objects, a.clutter, a.start_pose) == (b.objects, b.clutter, b.start_pose)
    assert (a.objects, a.start_pose) != (c.objects, c.start_pose)
    assert len(a.clutter) == 4 and a.camera.width == a.camera.height == 64


def test_sampled_yards_leave_room_for_the_robot_between_objects_and_a_clear_start():
    for seed in range(30):
        p = load_problem(FILE, seed=seed)
        for i, o in enumerate(p.objects):
            assert abs(o.position[0]) + o.radius <= p.yard[0] / 2 and abs(o.position[1]) + o.radius <= p.yard[1] / 2
            for other in p.objects[:i]:
                assert math.dist(o.position, other.position) >= o.radius + other.radius + 2 * p.robot.radius
            assert math.dist(o.position, p.start_pose[:2]) >= o.radius + p.robot.radius


@pytest.mark.parametrize("changes, message", [
    ({"goal": {"investigate": "dumpster"}}, "goal.investigate: unknown object 'dumpster' (objects: barrel, barricade, pylon, block)"),
    ({"goal": {"reach": "barrel"}}, "goal.reach: unknown key 'reach' (allowed: investigate)"),
    ({"clutter": {"count": -1}}, "clutter.count: expected a whole number >= 0, got -1"),
    ({"robot": {"start": [0.0, 0.0]}}, "robot.start: expected a list of 3 numbers, got [0.0, 0.0]"),
    ({"robot": {"start": [2.0, 0.5, 0.0]}}, "robot.start: the robot starts too close to 'barrel'"),
    ({"standoff": {"gap": -0.1}}, "standoff.gap: expected a number >= 0, got -0.1"),
    ({"yard": {"size": [8.0, "big"]}}, "yard.size[1]: expected a number, got 'big'"),
])
def test_bad_input_is_one_line_naming_the_field(changes, message):
    with pytest.raises(ProblemError) as err:
        problem_from_dict(nav_data(**changes), "nav.yaml", 0)
    text = str(err.value)
    assert "\n" not in text and text.startswith("nav.yaml: " + message), text


def test_bad_object_entries_are_named():
    data = nav_data()
    data["objects"]["barrel"]["shape"] = "sphere"
    with pytest.raises(ProblemError, match=r"objects\[barrel\]\.shape: unknown shape 'sphere'"):
        problem_from_dict(data, "nav.yaml", 0)
    data = nav_data()
    data["objects"]["pylon"]["size"] = [0.5, 0.4, 0.7]
    with pytest.raises(ProblemError, match=r"objects\[pylon\]\.size: a cone has one diameter"):
        problem_from_dict(data, "nav.yaml", 0)


def test_the_cli_reports_bad_input_in_one_line_with_exit_2(tmp_path):
    path = write_yaml(tmp_path / "bad.yaml", nav_data(goal={"investigate": "dumpster"}))
    r = subprocess.run([sys.executable, "-m", "tamp.solve", path], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "goal.investigate: unknown object 'dumpster'" in r.stderr
    assert "Traceback" not in r.stderr


def test_loading_a_navigation_file_imports_neither_the_stacking_domain_nor_ompl():
    """A file that names its domain is read as ours: no importer (the drake-tamp one lives in the stacking
    domain, which imports the arm layer and OMPL) is loaded to look at it."""
    import subprocess
    import sys

    code = ("import sys; from tamp import load_problem; p = load_problem('navigate'); "
            "print(p.domain, 'tamp.domains.stack' in sys.modules, 'ompl' in sys.modules, 'tamp.arm' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.split() == ["navigate", "False", "False", "False"], r.stdout + r.stderr
