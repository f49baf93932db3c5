"""The learned sampler in the navigation domain: weights chosen by domain, proposals of investigate(object)."""
from pathlib import Path

import numpy as np
import pytest
import torch

from learned.config import get_config
from learned.model import GoalPredictor, save_checkpoint
from learned.pose import encoding_for
from learned.sampler import LearnedGoalSampler
from learned.shipped import domain_weights
from tamp.domains.navigate import decode_pose, encode_pose, sampler_observation
from tamp.domains.navigate.task import Investigate, at_standoff, label_vocabulary, pose_of_q, q_of_pose
from tamp.domains.navigate.world import NavWorld
from tamp.problem import load_problem
from tamp.protocol import GoalSampler
from tamp.solver import make_sampler, solve

ROOT = Path(__file__).resolve().parents[2]
FILE = ROOT / "problems" / "navigate.yaml"


@pytest.fixture(scope="module")
def problem():
    return load_problem(FILE, seed=5)


@pytest.fixture(scope="module")
def obs(problem):
    world = NavWorld(problem)
    return sampler_observation(world, world.initial_state())


def test_the_pose_encoding_keeps_the_heading_without_a_wrap(problem):
    for yaw in (-3.1, -1.0, 0.0, 2.0, 3.1):
        q = np.array([1.5, -2.0, yaw])
        v = encode_pose(pose_of_q(q))
        assert v.shape == (6,) and np.allclose(decode_pose(v), pose_of_q(q), atol=1e-6)
    a, b = encode_pose(pose_of_q([0, 0, 3.14])), encode_pose(pose_of_q([0, 0, -3.14]))
    assert np.abs(a - b).max() < 0.01  # the same heading either side of pi encodes the same
    enc, _, gmax = encoding_for("navigate")
    assert np.allclose(enc(np.array([1.0, 2.0, 0.0, 0.0, 0.0, 0.5])), [1.0, 2.0, 0.0, np.cos(0.5), np.sin(0.5), 0.0])
    assert gmax == 1.0


def test_the_shipped_navigation_weights_are_small_and_chosen_by_domain():
    path = domain_weights("navigate")
    assert path.is_file() and path.stat().st_size < 5e6 and path != domain_weights("stack")
    s = make_sampler("learned", 0, "navigate")
    assert isinstance(s, LearnedGoalSampler) and isinstance(s, GoalSampler)
    assert s.vocab == ("none",) + tuple(f"investigate({o}):drive" for o in ("barrel", "barricade", "pylon", "block"))
    assert s.model.cfg.n_hypotheses == 4


def test_the_shipped_sampler_proposes_prior_and_value_from_the_image_and_pose(obs):
    s = LearnedGoalSampler.load(domain="navigate", seed=0, images=True)
    props = s.propose(obs, Investigate("barrel"), k=4)
    assert len(props) == 4 and [p.score for p in props] == sorted([p.score for p in props], reverse=True)
    for p in props:
        assert p.pose.shape == (4, 4) and np.allclose(p.pose[:3, :3] @ p.pose[:3, :3].T, np.eye(3), atol=1e-6)
        assert p.gripper == 0.0 and p.image.shape == (64, 64, 3) and 0.0 <= p.score <= 1.0
    prior = s.prior(obs)
    assert set(prior) == {Investigate(o) for o in ("barrel", "barricade", "pylon", "block")}
    assert 0.0 < sum(prior.values()) <= 1.0 + 1e-6 and 0.0 <= s.value(obs) <= 1.0
    again = LearnedGoalSampler.load(domain="navigate", seed=0).propose(obs, Investigate("barrel"), k=4)
    assert all(np.allclose(a.pose, b.pose, atol=1e-5) for a, b in zip(props, again))  # seeded, on either runtime


# What the shipped weights proposed for the start of problems/navigate.yaml at seed 5 (sampler seed 0, k=4), recorded
# on the code whose q held six numbers (x, y, 0, 0, 0, yaw): per proposal x, y, z, cos yaw, sin yaw and its score.
RECORDED_EE_POSE = (1.202298971, -2.988558398, 0.0, 0.0, 0.0, 0.349320705)
RECORDED = {
    "barrel": [
        (3.010247, 1.115816, 0.00156, -0.5759, 0.81752, 0.1734771),
        (2.694089, 0.774094, 0.008367, -0.178084, 0.984015, 0.0153059),
        (1.499723, 0.961153, 0.004929, 0.481215, 0.876603, 0.0005858),
        (1.21846, -0.982206, -0.007076, -0.93747, 0.348065, 0.0001454),
    ],
    "block": [
        (2.158877, -2.005335, 0.00475, 0.265833, 0.964019, 0.1761352),
        (3.124027, -1.105777, 0.003866, -0.8539, 0.520438, 0.0172594),
        (1.501046, -1.231108, 0.00881, 0.886624, 0.462492, 0.0007347),
        (1.309608, 0.172474, 0.02381, -0.13621, 0.99068, 0.0005297),
    ],
}
RECORDED_PRIOR = {"barrel": 0.4369167, "barricade": 0.1784164, "block": 0.1517134, "pylon": 0.2328737}
RECORDED_VALUE = 0.4801048


def test_the_three_joint_base_gives_the_shipped_weights_the_numbers_and_proposals_of_the_six_number_one(obs):
    assert obs.q.shape == (3,) and np.allclose(obs.ee_pose, RECORDED_EE_POSE, atol=1e-9, rtol=0)
    assert np.array_equal(obs.ee_pose, [obs.q[0], obs.q[1], 0.0, 0.0, 0.0, obs.q[2]])
    s = LearnedGoalSampler.load(domain="navigate", seed=0)
    for target, recorded in RECORDED.items():
        props = s.propose(obs, Investigate(target), k=4)
        got = [(p.pose[0, 3], p.pose[1, 3], p.pose[2, 3], p.pose[0, 0], p.pose[1, 0], p.score) for p in props]
        assert np.allclose(got, recorded, atol=2e-6, rtol=0), (target, got)
    prior = {a.target: p for a, p in s.prior(obs).items()}
    assert prior.keys() == RECORDED_PRIOR.keys()
    assert all(abs(prior[o] - RECORDED_PRIOR[o]) < 2e-6 for o in prior) and abs(s.value(obs) - RECORDED_VALUE) < 2e-6


def test_a_legacy_navigation_dataset_row_trains_on_the_pose_todays_observation_gives():
    """A shard written when q held six numbers: the network's input of each frame (its start's stored ee_pose,
    encoded) is what today's observation of that base pose (read back through the domain's migrate_q) encodes to."""
    import h5py

    from learned.data import load_shard
    from tamp.datagen.store import open_dataset, stored_states

    ds = open_dataset(ROOT / "tests" / "tamp" / "domains" / "navigate" / "data" / "legacy_dataset")
    enc, _, gmax = encoding_for("navigate")
    rows = load_shard(ds.shards[0], "all", 0.1, encode=enc, gripper_max=gmax)
    with h5py.File(ds.shards[0], "r") as f:
        starts, goals = f["frames/start"][:], f["frames/goal"][:]
    states = stored_states(ds, ds.shards[0])
    world = NavWorld(load_problem(FILE, seed=0), render=False)
    today = [enc(sampler_observation(world, s, image=False).ee_pose) for s in states]
    assert len(rows["ee"]) == 2 and all(s.q.shape == (3,) for s in states)
    for ee, goal_arm, start, goal in zip(rows["ee"], rows["goal_arm"], starts, goals):
        assert np.allclose(ee, today[start], atol=1e-6) and np.allclose(goal_arm, today[goal], atol=1e-6)


def test_no_gripper_is_none_in_the_observation_and_the_model_reads_it_as_a_closed_one(obs, problem):
    from dataclasses import replace

    assert obs.gripper is None and NavWorld(problem).observe(NavWorld(problem).initial_state()).gripper is None
    s = LearnedGoalSampler.load(domain="navigate", seed=0)
    closed = replace(obs, gripper=0.0)  # what a navigation observation held before None
    assert s.prior(obs) == s.prior(closed) and s.value(obs) == s.value(closed)
    assert all(np.array_equal(a.pose, b.pose) for a, b in zip(s.propose(obs, Investigate("barrel"), k=4),
                                                                LearnedGoalSampler.load(domain="navigate", seed=0)
                                                                .propose(closed, Investigate("barrel"), k=4)))


def test_an_untrained_model_plugs_into_the_shared_solve_and_its_proposals_are_verified(tmp_path, problem):
    """Mechanics: an untrained network's proposals reach the search and are checked against the
    standoff rule there, and none of them passes it (they are noise), so no plan within the budget."""
    torch.manual_seed(0)
    vocab = label_vocabulary(problem)
    path = tmp_path / "model.pt"
    save_checkpoint(GoalPredictor(get_config("tiny", num_labels=len(vocab))), path, vocabulary=list(vocab))
    s = LearnedGoalSampler.load(path, domain="navigate")
    r = solve(problem, s, seed=0, max_iterations=20, plan_time_limit_s=600)
    assert r.stats.sampler_calls > 0 and not r.success
    assert r.reason == "no plan within 20 iterations (20 of 20 proposals infeasible)"


def test_the_shipped_navigation_proposals_reach_standoffs_and_the_learned_solve_plans():
    """From the start image and pose alone the shipped weights put a proposal within the standoff
    tolerances of the goal object (what the planner checks) in most yards (measured: 80% of 20 yards
    within the first 8 proposals, 32% of all proposals), and the learned solve reaches the goal."""
    s = LearnedGoalSampler.load(domain="navigate", seed=0)
    any_hit = []
    for seed in range(100000, 100010):
        problem = load_problem(FILE, seed=seed)
        world = NavWorld(problem)
        obs = sampler_observation(world, world.initial_state())
        goal = problem.goal.investigate
        any_hit.append(any(at_standoff(problem, goal, q_of_pose(p.pose)) for p in s.propose(obs, Investigate(goal), k=8)))
    assert np.mean(any_hit) >= 0.6, any_hit
    for seed in (5, 11, 23):
        r = solve(load_problem(FILE, seed=seed), s, seed=seed)
        assert r.success, (seed, r.reason)
