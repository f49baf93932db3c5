"""A prompted (colour-agnostic) model: object-free roles, the option's colours as a prompt, a goal-conditioned
value and a per-option prior; trained on two datasets at once, planned with on colours it never saw."""
from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from learned.data import FrameStream
from learned.prompted_data import prompted
from learned.sampler import LearnedGoalSampler
from learned.train import train
from learned.train_config import TrainConfig
from tamp.cli import UserError
from tamp.datagen import generate, open_dataset
from tamp.datagen.store import Dataset
from tamp.registry import domain_of
from tamp.domains.stack.expert import ExpertConfig
from tamp.domains.stack.prompts import ROLES
from tamp.domains.stack.types import GoalSpec
from tamp.problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
RANDOM = ROOT / "problems" / "stack_random.yaml"


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    base = tmp_path_factory.mktemp("prompted")
    generate(str(ROOT / "problems/stack_obstacle.yaml"), base / "obstacle", 8, seed=1, workers=1, shard_size=4,
             progress=False)
    generate(str(RANDOM), base / "random", 8, seed=2, workers=1, shard_size=4, expert=ExpertConfig(goal_bias=0.8),
             progress=False)
    return [base / "obstacle", base / "random"]


@pytest.fixture(scope="module")
def run(datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    torch.manual_seed(0)
    res = train([str(d) for d in datasets], out, TrainConfig(steps=4, batch_size=8, eval_every=2, checkpoint_every=100,
                                                             progress=False, tensorboard=False, holdout=0.25),
                model_config="tiny", overrides=["object_yaw=true", "w_image_change=0.3", "arm_yaw_period=0.5",
                                                "w_block_yaw=1.0", "w_foot=1.0", "object_height=true",
                                                "camera_anchor=true", "hue_augment=0.75"])
    return out, res


def test_two_datasets_read_as_roles_with_prompts_goals_and_candidate_options(datasets):
    ds = prompted([open_dataset(d) for d in datasets])
    assert ds.vocabulary == ROLES and len(ds.shards) == 4
    batches = list(FrameStream(ds, split="all", batch_size=16, shuffle=False, epochs=1, drop_last=False))
    b = {k: torch.cat([x[k] for x in batches]) for k in batches[0]}
    assert int(b["action"].max()) < len(ROLES) and int(b["prev_label"].max()) < len(ROLES)
    assert (b["prompt"][:, :3].sum(1) > 0).all()  # every frame's block has a colour
    starts = b["prior_valid"] > 0.5
    assert starts.any() and (b["options_mask"][starts].sum(1) >= 2).all()  # the taken option and others
    assert not b["options_mask"][~starts].any()
    np.testing.assert_allclose(b["options_prompt"][starts, 0], b["prompt"][starts])  # taken option first
    assert (b["goal_code"].abs().sum(1) > 0).all()  # every trial stored its goal


def test_datasets_of_different_domains_cannot_train_one_model(datasets):
    nav = Dataset(Path("nav"), {"domain": "navigate", "label_vocabulary": ["none"], "shards": []}, [])
    with pytest.raises(ValueError, match="different domains"):
        prompted([open_dataset(datasets[0]), nav])


def test_a_run_on_two_datasets_trains_a_prompted_model(run):
    out, res = run
    ckpt = torch.load(out / "model.pt", weights_only=True)
    cfg = ckpt["config"]
    assert tuple(ckpt["vocabulary"]) == ROLES and cfg["num_labels"] == len(ROLES)
    assert cfg["prompt_dim"] == 6 and cfg["goal_dim"] == 9 and cfg["option_goal_dim"] == 6 and cfg["object_yaw"]
    assert res["step"] == 4 and np.isfinite(res["train"]["total"]) and res["train"]["yaw"] > 0
    assert cfg["object_height"] and res["train"]["block_height"] > 0 and res["train"]["block_anchor"] > 0
    assert cfg["camera_anchor"] and cfg["camera"]["width"] == 64  # the datasets' camera, stored for the ray


def _scene(seed, split="test"):
    problem = load_problem(RANDOM, seed=seed, split=split)
    d = domain_of(problem)
    world = d.make_world(problem)
    state = world.initial_state()
    return problem, d, world, state, d.sampler_observation(world, state)


SHIPPED = ROOT / "learned" / "weights" / "stack_prompted" / "model.pt"
HELD_OUT = {"cyan", "magenta"}  # stack_random.yaml's test-split colours: never in the training data


def test_the_prompted_sampler_plans_with_colours_it_never_saw():
    """The shipped prompted weights on a held-out world: a plan is found whose options name a colour they
    never saw, and it passes the kinematic execution check (physics: test_planning's CLI test)."""
    from tamp.solver import solve

    seed = 100001
    problem, d, world, state, obs = _scene(seed)
    assert HELD_OUT & {b.name for b in problem.blocks}
    s = LearnedGoalSampler.load(SHIPPED, seed=seed)
    with pytest.raises(UserError, match="use_problem"):
        s.value(obs)
    s.check_problem(problem)  # nothing refused: colours are prompts
    legal = d.legal_actions(d.symbolic_state(world, state))
    prior = s.prior(obs)
    assert set(legal) <= set(prior) and sum(prior.values()) == pytest.approx(1.0, abs=1e-5)
    v = s.value(obs)
    other = load_problem(RANDOM, seed=seed, split="test")
    object.__setattr__(other, "goal", GoalSpec(any_stack=5))
    s.use_problem(other)
    assert s.value(obs) != pytest.approx(v, abs=1e-7)  # the value reads the goal
    r = solve(problem, LearnedGoalSampler.load(SHIPPED, seed=seed), seed=seed, world=world, verify="kinematic")
    assert r.success, r.reason
    assert r.verification["kind"] == "kinematic" and r.verification["verdict"] == "verified"
    used = {o.block for o in r.plan.options} | {o.target for o in r.plan.options if o.target}
    assert HELD_OUT & used, [str(o) for o in r.plan.options]  # it moved or stacked on a colour it never saw


def test_a_camera_anchored_model_warns_of_a_problem_seen_by_another_camera(run, capsys):
    out, _ = run
    s = LearnedGoalSampler.load(out / "model.pt", runtime="torch")
    problem = load_problem(RANDOM, seed=3, split="test")
    s.use_problem(problem)
    assert "camera" not in capsys.readouterr().err
    moved = dataclasses.replace(problem, camera=dataclasses.replace(problem.camera, distance=problem.camera.distance + 0.2))
    s.use_problem(moved)
    assert "the problem's camera differs" in capsys.readouterr().err


def test_the_onnx_export_of_a_prompted_model_matches_torch(run, tmp_path):
    pytest.importorskip("onnx")
    out, _ = run
    weights = tmp_path / "model.pt"
    weights.write_bytes((out / "model.pt").read_bytes())
    proc = subprocess.run([sys.executable, "-m", "learned.export", str(weights)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    problem, d, world, state, obs = _scene(5)
    t = LearnedGoalSampler.load(weights, runtime="torch", seed=1)
    o = LearnedGoalSampler.load(weights, runtime="onnx", seed=1)
    assert type(o.runtime).__name__ == "OnnxRuntime"
    for s in (t, o):
        s.check_problem(problem)
    assert o.value(obs) == pytest.approx(t.value(obs), abs=1e-5)
    pt, po = t.prior(obs), o.prior(obs)
    assert max(abs(pt[a] - po[a]) for a in pt) < 1e-5
    legal = d.legal_actions(d.symbolic_state(world, state))
    a, b = t.propose_many(obs, legal, 4), o.propose_many(obs, legal, 4)
    assert max(np.abs(x.pose - y.pose).max() for k in a for x, y in zip(a[k], b[k])) < 1e-4


def test_imagine_returns_goal_images_with_the_proposals_poses(run, tmp_path):
    pytest.importorskip("onnx")
    out, _ = run
    weights = tmp_path / "model.pt"
    weights.write_bytes((out / "model.pt").read_bytes())
    subprocess.run([sys.executable, "-m", "learned.export", str(weights)], check=True, capture_output=True, timeout=300)
    problem, d, world, state, obs = _scene(7)
    action = d.legal_actions(d.symbolic_state(world, state))[0]
    s = LearnedGoalSampler.load(weights, seed=4)  # the ONNX runtime: imagine loads torch for the images
    s.check_problem(problem)
    imagined = s.imagine(obs, action, 4)
    assert all(p.image.shape == (64, 64, 3) and p.image.dtype == np.uint8 for p in imagined)
    again = LearnedGoalSampler.load(weights, seed=4)
    again.check_problem(problem)
    plain = again.propose(obs, action, 4)
    assert all(p.image is None for p in plain)
    assert all(np.allclose(a.pose, b.pose, atol=1e-4) for a, b in zip(imagined, plain))
