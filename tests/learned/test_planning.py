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
from tamp.registry import get_domain
from tamp.domains.stack import contact as physics
from tamp.domains.stack.options import Action
from tamp.problem import load_problem
from tamp.domains.stack.samplers import GeometricGoalSampler, sampler_observation, truth_of
from tamp.solver import DEFAULT_SAMPLER
from tamp.domains.stack.world import World
from tamp.plan import SearchStats

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems/stack_obstacle.yaml"
SEEDS = (100001, 100002, 100003, 100004, 100005)


@pytest.fixture(scope="module")
def sampler():
    s = LearnedGoalSampler.load()  # the default: the prompted stack_hue, told the problem as solve() tells it
    s.use_problem(load_problem(PROBLEM, seed=SEEDS[0]))  # every seed of the file has the same blocks and goal
    return s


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
        centre = state.object_poses[block][:3, 3]
        best = min(np.linalg.norm(p.pose[:2, 3] - centre[:2]) for p in props)
        assert best <= physics.GRASP_TOL_X, (block, best)
        assert abs(props[0].pose[2, 3] - centre[2]) <= physics.GRASP_TOL_Z + 0.01, (block, props[0].pose[2, 3])


def _picked(world, state, block):
    """The state after a verified pick of `block` (the geometric baseline's first feasible grasp), as
    the search reaches it: the block in the fingers, the arm lifted."""
    refiner = get_domain("stack").make_refiner(world, SearchStats(), 0)
    truth = truth_of(world, state)
    for p in GeometricGoalSampler(seed=0).propose(sampler_observation(world, state, image=False),
                                                  Action("pick", block), 8, truth=truth):
        r = refiner.refine(state, Action("pick", block), p)
        if r.ok:
            return r.end_state
    return None


def test_place_proposals_put_the_held_block_within_the_release_rule_of_the_target(sampler):
    """Queried as the planner queries them: holding the block, after its pick, with the release rule's
    tolerances (centre of mass over the target's top, COM_MARGIN inside its edges, `physics.com_over`;
    dropped at most MAX_DROP), every (held, target) pair of every scene whose pick is feasible. Measured
    with the shipped weights under the older 3.5 cm-radius rule: 113 queries on 10 scenes, 93% within
    tolerance, median 0.6 cm; the misses (4.5-11 cm) are left to the search, which asks for more
    proposals or another option. Here: at least 85% and a 1.5 cm median."""
    errors, drops, over = [], [], []
    for seed in SEEDS:
        world = World(load_problem(PROBLEM, seed=seed))
        state, names = world.initial_state(), world.problem.block_names
        for held in names:
            s = _picked(world, state, held)
            if s is None:
                continue  # no feasible grasp: the planner never holds it here
            obs = sampler_observation(world, s, prev_label=f"pick({held}):lift")
            for target in (n for n in names if n != held):
                top = s.object_poses[target][:3, 3] + [0.0, 0.0, world.problem.block(target).size / 2]
                best = None
                T, size = s.object_poses[target], world.problem.block(target).size
                for p in sampler.propose(obs, Action("place", held, target), k=4):
                    B = p.pose @ s.grasp  # where the held block would be at the release pose
                    e = (float(np.linalg.norm(B[:2, 3] - top[:2])), B[2, 3] - world.problem.block(held).size / 2 - top[2],
                         physics.com_over(B, T, size))
                    best = e if best is None or e[:2] < best[:2] else best
                errors.append(best[0])
                drops.append(best[1])
                over.append(best[2])
    errors, drops, over = np.array(errors), np.array(drops), np.array(over)
    ok = over & (drops >= -0.005) & (drops <= physics.MAX_DROP)
    assert len(errors) >= 40
    assert ok.mean() >= 0.85 and np.median(errors) <= 0.015, (ok.mean(), np.round(100 * errors, 1))


def test_the_default_solve_uses_the_learned_sampler_and_succeeds(tmp_path):
    assert DEFAULT_SAMPLER == "learned"
    out = tmp_path / "plan.json"
    proc = subprocess.run([sys.executable, "-m", "tamp.solve", str(PROBLEM), "--seed", str(SEEDS[0]),
                           "--json", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    result = json.loads(out.read_text())
    assert result["sampler"] == "learned"
    assert result["success"] is True


def test_a_solve_asked_for_images_imagines_them_and_one_not_asked_does_not():
    from tamp.search import imagined_rows
    from tamp.solver import solve

    problem = load_problem(PROBLEM, seed=SEEDS[0])
    for images in (True, False):
        r = solve(problem, "learned", seed=SEEDS[0], images=images)
        entries = [e for row in imagined_rows(r.search) for e in row["entries"]]
        assert r.success and entries, r.reason
        assert all((e["image"] is not None) == images for e in entries)
        assert all(e["image"].shape == (64, 64, 3) for e in entries if images)


def test_the_imagination_grid_shows_the_actual_goal_beside_the_imagined_ones(tmp_path):
    from tamp.imagine import imagination_grid
    from tamp.search import imagined_rows
    from tamp.solver import solve

    problem = load_problem(PROBLEM, seed=SEEDS[0])
    r = solve(problem, "learned", seed=SEEDS[0], images=True)
    rows = imagined_rows(r.search)
    n = len(r.plan.options)
    assert r.success and n <= len(rows) <= n + 1  # (the goal node has no row when it was never expanded)
    assert all(row["actual"] is not None for row in rows[:n]) and all(row["actual"] is None for row in rows[n:])
    first = r.plan.steps[0]
    np.testing.assert_allclose(rows[0]["actual"].q, first.waypoints[-1])  # where the first sub-action ended
    import matplotlib.image

    path = imagination_grid(get_domain("stack").make_world(problem), rows, tmp_path / "grid.png")
    img = matplotlib.image.imread(path)
    assert img.ndim == 3 and img.shape[1] > img.shape[0]


PROMPTED = ROOT / "learned" / "weights" / "stack_prompted" / "model.pt"


def test_the_prompted_weights_plan_a_world_with_colours_they_never_saw(tmp_path):
    """learned/weights/stack_prompted names blocks by colour: a held-out stack_random world (cyan and magenta
    never appeared in training) is planned, executed and verified in physics from the CLI."""
    out = tmp_path / "plan.json"
    proc = subprocess.run([sys.executable, "-m", "tamp.solve", "problems/stack_random.yaml", "--split", "test",
                           "--seed", "100001", "--weights", str(PROMPTED), "--json", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    result = json.loads(out.read_text())
    assert result["sampler"] == "learned" and result["success"] is True
    problem = load_problem(ROOT / "problems/stack_random.yaml", seed=100001, split="test")
    assert {"cyan", "magenta"} & {b.name for b in problem.blocks}
