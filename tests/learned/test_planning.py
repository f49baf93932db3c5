"""The shipped weights plan: proposals land on the true blocks, and the default solve uses them.

The scenes are seeds far above any training trial's world (datagen draws trial worlds from
SeedSequence, the CLI from --seed; 1000xx is used by neither the shipped dataset nor the tests).
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from learned.sampler import LearnedGoalSampler
from tamp.domains.stack import contact as physics
from tamp.domains.stack.options import Action
from tamp.problem import load_problem
from tamp.domains.stack.samplers import STACK_OFFSET, sampler_observation
from tamp.solve import DEFAULT_SAMPLER
from tamp.domains.stack.world import World

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems/stack_obstacle.yaml"
SEEDS = (100001, 100002, 100003)


@pytest.fixture(scope="module")
def sampler():
    return LearnedGoalSampler.load()


@pytest.fixture(scope="module", params=SEEDS)
def scene(request):
    problem = load_problem(PROBLEM, seed=request.param)
    world = World(problem)
    state = world.initial_state()
    # the learned sampler gets no privileged state: only the image and the robot's own state
    return world, state, sampler_observation(world, state)


def test_pick_proposals_land_within_grasp_tolerance_of_the_true_block(sampler, scene):
    world, state, obs = scene
    for block in world.problem.block_names:
        props = sampler.propose(obs, Action("pick", block), k=4)
        centre = state.block_poses[block][:3, 3]
        best = min(np.linalg.norm(p.pose[:2, 3] - centre[:2]) for p in props)
        assert best <= physics.GRASP_TOL_X, (block, best)
        assert abs(props[0].pose[2, 3] - centre[2]) <= physics.GRASP_TOL_Z + 0.01, (block, props[0].pose[2, 3])


def test_place_proposals_land_above_the_true_target(sampler, scene):
    world, state, obs = scene
    names = world.problem.block_names
    for held, target in zip(names, names[1:] + names[:1]):
        props = sampler.propose(obs, Action("place", held, target), k=4)
        centre = state.block_poses[target][:3, 3]
        best = min(np.linalg.norm(p.pose[:2, 3] - centre[:2]) for p in props)
        assert best <= physics.STACK_TOLERANCE, (held, target, best)
        assert min(abs(p.pose[2, 3] - centre[2] - STACK_OFFSET) for p in props) <= 0.03


def test_the_default_solve_uses_the_learned_sampler_and_succeeds(tmp_path):
    assert DEFAULT_SAMPLER == "learned"
    out = tmp_path / "plan.json"
    proc = subprocess.run([sys.executable, "-m", "tamp.solve", str(PROBLEM), "--seed", str(SEEDS[0]),
                           "--json", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    result = json.loads(out.read_text())
    assert result["sampler"] == "learned"
    assert result["success"] is True
