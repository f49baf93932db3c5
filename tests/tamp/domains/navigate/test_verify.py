"""Saved navigation scenes and plans: --scene-out writes the sampled yard as an explicit problem file, and
python -m tamp.verify replays a saved drive in physics (0 verified, 1 failed naming the obstacle, 2 bad input)."""
import json
from pathlib import Path

import numpy as np
import pytest

from tamp.cli import UserError
from tamp.domains.navigate.problem import scene_data
from tamp.problem import ProblemError, load_problem, problem_from_dict
from tamp.solve import main as solve_main
from tamp.verify import main as verify_main

from .conftest import nav_data, write_yaml

ROOT = Path(__file__).resolve().parents[4]


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """The fixture yard solved by the CLI (geometric sampler, physics): its scene file and plan JSON."""
    d = tmp_path_factory.mktemp("nav_saved")
    problem = write_yaml(d / "yard.yaml", nav_data())
    assert solve_main([problem, "--sampler", "geometric", "--scene-out", str(d / "scene.yaml"),
                       "--json", str(d / "plan.json")]) == 0
    return d


def test_a_sampled_yard_written_as_a_scene_reads_back_the_same():
    sampled = load_problem(ROOT / "problems/navigate.yaml", seed=5)
    scene = problem_from_dict(scene_data(sampled), "<scene>", seed=99)
    assert scene.objects == sampled.objects and scene.start_pose == sampled.start_pose
    assert scene.clutter == sampled.clutter and len(scene.clutter) == 4
    assert (scene.goal, scene.standoff, scene.robot, scene.yard) == (sampled.goal, sampled.standoff, sampled.robot,
                                                                    sampled.yard)


def test_a_saved_drive_replays_in_physics_and_fails_when_edited_through_the_barrel(saved, tmp_path, capsys):
    doc = json.loads((saved / "plan.json").read_text())
    assert doc["verification"]["kind"] == "physics" and doc["verification"]["verdict"] == "verified"
    assert verify_main([str(saved / "scene.yaml"), str(saved / "plan.json")]) == 0
    assert "VERIFIED (physics)" in capsys.readouterr().out
    # the path edited by hand: straight on from the start (-2, 0) through the barrel at (2, 0)
    x = np.linspace(-2.0, 2.5, 91)
    doc["plan"] = doc["plan"][-1:]
    doc["plan"][0]["trajectory"] = {"t": list(np.linspace(0.0, 4.5, 91)),
                                    "q": [[float(v), 0.0, 0.0] for v in x]}
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(doc))
    assert verify_main([str(saved / "scene.yaml"), str(edited), "--json", str(tmp_path / "v.json")]) == 1
    out = capsys.readouterr().out
    assert "FAILED (physics)" in out and "base touched barrel at t=" in out, out
    record = json.loads((tmp_path / "v.json").read_text())["verification"]
    assert record["verdict"] == "failed" and "barrel" in record["kinematic"]["reason"]
    assert verify_main([str(saved / "scene.yaml"), str(edited), "--verify", "kinematic"]) == 1
    assert "contact with barrel" in capsys.readouterr().out


def test_a_stacking_plan_or_a_box_on_the_start_is_bad_input(saved, tmp_path):
    doc = json.loads((saved / "plan.json").read_text())
    doc["plan"][0]["option"] = "pick(red)"
    (tmp_path / "stack.json").write_text(json.dumps(doc))
    with pytest.raises(UserError, match="not a navigation option"):
        verify_main([str(saved / "scene.yaml"), str(tmp_path / "stack.json")])
    boxed = nav_data(clutter={"boxes": [{"size": [0.4, 0.4, 0.4], "position": [-2.2, 0.1]}]})
    with pytest.raises(ProblemError, match=r"clutter\.boxes\[0\]\.position.*covers the robot's start"):
        problem_from_dict(boxed, "<boxed>", 0)
