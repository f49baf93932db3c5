"""A third domain (tests.toy_domain), written only against the documented Domain interface and
named by its module path (not in the registry), runs through the shared problem loading, search, solve and datagen."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

import tamp.registry
from tamp.datagen import generate, open_dataset
from tamp.plan import Plan, PlanStep
from tamp.problem import ProblemError, load_problem, problem_from_dict
from tamp.search import SearchConfig
from tamp.solver import solve

PROBLEM = {"domain": "tests.toy_domain", "name": "toy-reach", "plane": [4.0, 3.0], "start": [-1.5, 0.0],
           "marks": {"a": [0.0, 1.2], "b": [1.5, 0.0]}, "jitter": 0.05,
           "obstacle": {"center": [0.0, 0.0], "radius": 0.5}, "tolerance": 0.1, "goal": {"reach": "b"}}
# The disc sits between the start and mark b, so reaching b takes a detour over mark a.


@pytest.fixture(autouse=True)
def toy(monkeypatch):
    """The toy domain, by its module path (not registered; the domain cache is restored afterwards)."""
    monkeypatch.setattr(tamp.registry, "_loaded", dict(tamp.registry._loaded))
    return tamp.registry.get_domain("tests.toy_domain")


def write_problem(tmp_path: Path, data: dict = PROBLEM) -> Path:
    path = tmp_path / "toy.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_toy_problem_file_loads_and_the_seed_jitters_the_marks(tmp_path, toy):
    path = write_problem(tmp_path)
    p0, p0_again, p1 = load_problem(path, seed=0), load_problem(path, seed=0), load_problem(path, seed=1)
    assert (p0.domain, p0.name, p0.goal, p0.source) == ("tests.toy_domain", "toy-reach", "b", str(path))
    assert p0 == p0_again and p0.marks != p1.marks
    for name, nominal in PROBLEM["marks"].items():
        assert np.abs(p0.mark(name) - nominal).max() <= 0.05
    assert toy.vocabulary(p0) == ("none", "reach(a):move", "reach(b):move")


@pytest.mark.parametrize("change, field, words", [
    ({"goal": {"reach": "c"}}, "goal.reach", "unknown mark 'c'"),
    ({"marks": {"a": [0.0, 1.2]}}, "marks.b", "missing required key"),
    ({"marks": {"a": [0.0, 1.2], "b": [0.2, 0.1]}}, "marks.b", "inside the obstacle"),
    ({"obstacle": {"radius": -1}}, "obstacle.radius", "positive"),
    ({"tolerance": "small"}, "tolerance", "expected a number"),
    ({"speed": 2}, "speed", "unknown key"),
])
def test_a_malformed_toy_problem_gives_a_one_line_error_naming_the_field(tmp_path, change, field, words):
    path = write_problem(tmp_path, {**PROBLEM, **change})
    with pytest.raises(ProblemError) as err:
        load_problem(path)
    text = str(err.value)
    assert err.value.field == field and words in err.value.message
    assert text.startswith(f"{path}: {field}: ") and "\n" not in text


def test_geometric_solve_detours_around_the_obstacle_and_execution_succeeds():
    problem = problem_from_dict(PROBLEM, seed=0)
    r = solve(problem, "geometric", seed=0)
    assert r.solved and r.success, r.reason
    assert [str(o) for o in r.plan.options] == ["reach(a)", "reach(b)"]
    assert [s.label for s in r.plan.steps] == ["reach(a):move", "reach(b):move"]
    assert r.stats.infeasible_proposals >= 1  # the direct move to b crosses the disc
    first, last = r.plan.steps[0].trajectory, r.plan.steps[-1].trajectory
    assert np.allclose(first.q[0][:2], PROBLEM["start"])
    assert np.linalg.norm(last.q[-1][:2] - problem.mark("b")) <= problem.tolerance
    assert r.plan.duration > 0 and r.frames[-1][0] == pytest.approx(r.plan.duration)
    again = solve(problem, "geometric", seed=0)
    assert [s.label for s in again.plan.steps] == [s.label for s in r.plan.steps]
    for a, b in zip(again.plan.steps, r.plan.steps):
        assert np.array_equal(a.waypoints, b.waypoints) and np.array_equal(a.trajectory.t, b.trajectory.t)


def test_greedy_search_finds_the_same_detour():
    r = solve(problem_from_dict(PROBLEM, seed=0), "geometric", seed=0, search="greedy")
    assert r.success and [str(o) for o in r.plan.options] == ["reach(a)", "reach(b)"]


def test_a_domain_without_a_simulator_is_verified_by_its_kinematic_rules_with_a_note():
    r = solve(problem_from_dict(PROBLEM, seed=0), "geometric", seed=0, verify="physics")
    assert r.success, r.reason
    v = r.verification
    assert v["kind"] == "kinematic" and v["sim_time_s"] is None and "no physics simulation" in v["note"]
    assert set(v["final_object_poses"]) == {"a", "b"}  # the record in the domain's words, not a block's


def test_the_toy_state_is_a_two_joint_robot_with_no_gripper_and_named_marks(toy):
    """The shared state fits a robot of any length: nothing of the stacking task is stored."""
    world = toy.make_world(problem_from_dict(PROBLEM, seed=0))
    state = world.initial_state()
    assert state.q.shape == (2,) and state.joints == ("x", "y") and state.gripper is None
    obs = toy.sampler_observation(world, state, image=False)
    assert obs.q.shape == (2,) and np.array_equal(obs.q, state.q)  # its own two joints, not padded
    assert np.array_equal(obs.ee_pose, [*state.q, 0.0, 0.0, 0.0, 0.0])  # the six-number pose a network would read
    assert set(state.object_poses) == {"a", "b"} and state.held is None
    r = solve(problem_from_dict(PROBLEM, seed=0), "geometric", seed=0)
    assert r.success and all(s.trajectory.q.shape[1] == 2 for s in r.plan.steps)
    assert r.frames[-1][1].q.shape == (2,)


def test_an_unobstructed_goal_is_reached_in_one_move():
    r = solve(problem_from_dict({**PROBLEM, "goal": {"reach": "a"}}, seed=0), "geometric", seed=0, search="mcts")
    assert r.success and [str(o) for o in r.plan.options] == ["reach(a)"]


def test_the_uniform_baseline_exhausts_its_proposals_and_reports_no_plan():
    cfg = SearchConfig(max_iterations=500)  # default time budget; the tree runs dry long before it
    r = solve(problem_from_dict(PROBLEM, seed=0), "uniform", seed=0, config=cfg, search="mcts")
    assert not r.solved and not r.success and r.plan is None
    assert r.reason.startswith("no plan: every option and proposal was tried after")
    # random points rarely land within 0.1 m of a mark: nearly every proposal is refused
    assert r.stats.proposals_checked >= 2 * cfg.k and r.stats.infeasible_proposals >= r.stats.proposals_checked - 2
    assert r.stats.iterations < cfg.max_iterations  # the tree ran dry before the budget


def test_a_known_plan_that_crosses_the_obstacle_fails_execution(toy):
    problem = problem_from_dict(PROBLEM, seed=0)
    world = toy.make_world(problem)
    state = world.initial_state()
    from tests.toy_domain import Reach, segment
    straight = PlanStep(Reach("b"), "reach(b):move", np.eye(4), 0.0, segment(state.q, problem.mark("b")))
    result = toy.execute(world, state, Plan((Reach("b"),), (toy.timed(straight, world),)))
    assert not result.success and "contact with the obstacle" in result.reason
    assert result.final_state.q[0] < -0.5  # stopped before the disc


def test_datagen_writes_a_toy_dataset_that_reads_back(tmp_path, toy):
    path = write_problem(tmp_path)
    out = tmp_path / "ds"
    m = generate(str(path), out, 7, seed=3, workers=2, shard_size=4, progress=False)  # workers import it by name
    ds = open_dataset(out)
    assert ds.manifest["counts"] == m["counts"] and ds.manifest["domain"] == "tests.toy_domain" and len(ds.shards) == 2
    assert ds.vocabulary == ("none", "reach(a):move", "reach(b):move")
    trials = frames = successes = 0
    for shard in ds.shards:
        with h5py.File(shard, "r") as f:
            n_obs = len(f["obs/image"])
            assert f["obs/image"].shape[1:] == (64, 64, 3) and f["state/block_poses"].shape == (n_obs, 2, 4, 4)
            assert f["state/q"].shape == f["obs/q"].shape == (n_obs, 2) and f["obs/ee_pose"].shape == (n_obs, 6)
            assert set(f["frames/label"][()]) <= {1, 2} and f["frames/goal"][()].max() < n_obs
            trials += len(f["trials/seed"])
            successes += int(f["trials/success"][()].sum())
            frames += len(f["frames/label"])
    assert m["counts"] == {"trials": 7, "successes": successes, "frames": frames} and trials == 7
    assert 0 < successes < 7  # the noisy expert sometimes drives straight into the disc, or misses
    assert frames >= 7
    failures = {k for e in m["shards"] for k in e["failures"]}
    assert failures and failures <= {"contact", "missed", "planning"}


def test_a_domain_without_a_learned_model_refuses_the_learned_sampler_in_one_line(tmp_path, toy):
    from tamp.cli import UserError

    problem = load_problem(write_problem(tmp_path), seed=0)
    with pytest.raises(UserError, match=r"^sampler: the 'tests.toy_domain' domain has no learned sampler "
                                        r"\(choose from geometric, uniform\)$"):
        solve(problem, sampler="learned", seed=0)


def test_a_module_whose_domain_has_another_name_is_refused(monkeypatch):
    import tests.toy_domain as module

    monkeypatch.setattr(tamp.registry, "_loaded", {})
    monkeypatch.setattr(module, "DOMAIN", dataclasses.replace(module.DOMAIN, name="toy"))
    with pytest.raises(KeyError, match="defines a domain named 'toy', not 'tests.toy_domain'"):
        tamp.registry.get_domain("tests.toy_domain")
