"""The shipped learned sampler in the loop: proposals near the true grasps, the default solve,
and the plug-in examples (each runs as a user would run it)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from learned import LearnedGoalSampler, weights_available
from tamp import World, load_problem
from tamp.options import Action

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = str(ROOT / "problems" / "stack_obstacle.yaml")


@pytest.fixture(scope="module")
def sampler():
    assert weights_available(), "learned/weights/model.pt must ship with the repository"
    return LearnedGoalSampler.load(seed=0)


def test_proposals_land_near_the_true_grasps_from_pixels_alone(sampler):
    errors = []
    for seed in range(100, 105):
        world = World(load_problem(PROBLEM, seed=seed))
        state = world.initial_state()
        obs = world.observe(state)  # no true state attached: image and robot state only
        assert obs.state is None
        for block, X in state.block_poses.items():
            props = sampler.propose(obs, Action("pick", block), k=8)
            errors.append(min(np.linalg.norm(p.pose[:3, 3] - X[:3, 3]) for p in props))
    errors = np.array(errors)
    # best of 8 proposals: the grasp rule tolerates 1.5 cm across the pads
    assert np.median(errors) < 0.02, np.round(errors, 3)
    assert np.mean(errors < 0.03) >= 0.75, np.round(errors, 3)


def test_default_solve_uses_the_learned_sampler_and_succeeds(tmp_path):
    out = tmp_path / "plan.json"
    r = subprocess.run([sys.executable, "-m", "tamp.solve", PROBLEM, "--json", str(out), "--imagine",
                        str(tmp_path / "imagine.png")], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    doc = json.loads(out.read_text())
    assert doc["sampler"] == "learned" and doc["success"]
    assert (tmp_path / "imagine.png").stat().st_size > 10_000


@pytest.mark.parametrize("script", ["ompl_goal.py", "pddlstream_stream.py", "greedy_planner.py"])
def test_adapter_examples_run_with_the_learned_sampler(script):
    r = subprocess.run([sys.executable, f"examples/{script}", "--sampler", "learned"], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "sampler learned" in r.stdout
