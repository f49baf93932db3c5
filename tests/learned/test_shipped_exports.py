"""The shipped ONNX exports (what a solve runs, on ONNX Runtime) give the shipped .pt weights' outputs
(what torch computes) on real observations of their domains' problems, to a tight tolerance."""
from pathlib import Path

import numpy as np
import pytest

from learned.sampler import LearnedGoalSampler
from tamp.registry import domain_of
from tamp.problem import load_problem

pytest.importorskip("onnxruntime")

ROOT = Path(__file__).resolve().parents[2]
WEIGHTS = ROOT / "learned" / "weights"
SHIPPED = {  # weights file -> (its domain, a problem of that domain, the split of its worlds)
    "model.pt": ("stack", "stack_obstacle", None),
    "stack_prompted/model.pt": ("stack", "stack_random", "test"),
    "stack_hue/model.pt": ("stack", "stack_random", "test"),
    "stack_broad/model.pt": ("stack", "stack_broad", "test"),
    "navigate/model.pt": ("navigate", "navigate", None),
}
SEEDS = (0, 7, 100001)
# float32 ONNX Runtime against torch: stack_hue's largest pose difference is 1.4e-4 m (0.14 mm) on these
# observations, the others' 2e-5 m; a stale or wrong export is off by centimetres. Scores: up to 1.1e-5 where a
# score carries a rest level's weight (a Gaussian of the height read, learned.model.LEVEL_SIGMA_M)
POSE_TOL, SCORE_TOL = 3e-4, 3e-5


def test_every_shipped_weights_file_and_export_is_compared():
    assert sorted(str(p.relative_to(WEIGHTS)) for p in WEIGHTS.rglob("*.pt")) == sorted(SHIPPED)
    for name in SHIPPED:
        weights = WEIGHTS / name
        assert weights.with_suffix(".encoder.onnx").is_file() and weights.with_suffix(".imagine.onnx").is_file()


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_the_shipped_onnx_export_gives_the_shipped_weights_outputs(name):
    domain, problem_name, split = SHIPPED[name]
    weights = WEIGHTS / name
    onnx_run = LearnedGoalSampler.load(weights, seed=11, runtime="onnx", domain=domain)  # refuses a stale export
    torch_run = LearnedGoalSampler.load(weights, seed=11, runtime="torch", domain=domain)
    assert type(onnx_run.runtime).__name__ == "OnnxRuntime" and type(torch_run.runtime).__name__ == "TorchRuntime"
    for seed in SEEDS:
        problem = load_problem(problem_name, seed=seed, **({"split": split} if split else {}))
        d = domain_of(problem)
        world = d.make_world(problem)
        state = world.initial_state()
        obs = d.sampler_observation(world, state)
        for s in (onnx_run, torch_run):
            s.check_problem(problem)
        assert onnx_run.value(obs) == pytest.approx(torch_run.value(obs), abs=SCORE_TOL), seed
        po, pt = onnx_run.prior(obs), torch_run.prior(obs)
        assert po.keys() == pt.keys() and max(abs(po[a] - pt[a]) for a in pt) < SCORE_TOL, seed
        legal = d.legal_actions(d.symbolic_state(world, state))
        if d.name == "stack":  # places too: their targets leave the block in the hand (the tool point) out
            from tamp.domains.stack.options import Action

            names = problem.block_names
            legal = list(legal) + [Action("place", names[0], names[1]), Action("place", names[1], names[-1])]
        a, b = onnx_run.propose_many(obs, legal, 4), torch_run.propose_many(obs, legal, 4)
        assert a.keys() == b.keys() == set(legal)
        for act in legal:
            assert len(a[act]) == len(b[act]) == 4
            assert max(np.abs(x.pose - y.pose).max() for x, y in zip(a[act], b[act])) < POSE_TOL, (seed, act)
            assert max(abs(x.score - y.score) for x, y in zip(a[act], b[act])) < SCORE_TOL, (seed, act)
