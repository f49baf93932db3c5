"""LearnedGoalSampler mechanics on an untrained tiny model (the trained one is tested in test_planning)."""
import numpy as np
import pytest
import torch

from learned.config import get_config
from learned.model import GoalPredictor, save_checkpoint
from learned.sampler import LearnedGoalSampler
from tamp.cli import UserError
from tamp.domains.stack.options import Action, label_vocabulary
from tamp.protocol import GoalSampler
from tamp.state import Observation

VOCAB = label_vocabulary(("red", "blue", "yellow", "green"))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    torch.manual_seed(0)
    model = GoalPredictor(get_config("tiny", num_labels=len(VOCAB)))
    path = tmp_path_factory.mktemp("w") / "model.pt"
    save_checkpoint(model, path, vocabulary=list(VOCAB))
    return path


def observation():
    rng = np.random.default_rng(0)
    return Observation(image=rng.integers(0, 255, (64, 64, 3), dtype=np.uint8),
                       ee_pose=np.array([-0.5, 0.0, 0.5, np.pi, 0.0, 0.3]), gripper=0.085, q=np.zeros(6))


def test_learned_sampler_follows_the_protocol_without_the_true_state(tiny):
    s = LearnedGoalSampler.load(tiny)
    assert isinstance(s, GoalSampler)
    obs = observation()  # obs.state is None: the sampler must not need it
    props = s.propose(obs, Action("pick", "red"), k=6)
    assert len(props) == 6
    assert all(p.pose.shape == (4, 4) and p.image.shape == (64, 64, 3) for p in props)
    assert all(0.0 <= p.score <= 1.0 for p in props)
    assert [p.score for p in props] == sorted((p.score for p in props), reverse=True)
    prior = s.prior(obs)
    assert set(prior) == {Action("pick", b) for b in ("red", "blue", "yellow", "green")} | {
        Action("place", b, t) for b in ("red", "blue", "yellow", "green") for t in ("red", "blue", "yellow", "green")
        if b != t}
    assert all(v >= 0 for v in prior.values()) and sum(prior.values()) <= 1.0 + 1e-6
    assert 0.0 <= s.value(obs) <= 1.0


def test_same_seed_same_proposals(tiny):
    a = LearnedGoalSampler.load(tiny, seed=3).propose(observation(), Action("place", "red", "blue"), 4)
    b = LearnedGoalSampler.load(tiny, seed=3).propose(observation(), Action("place", "red", "blue"), 4)
    assert all(np.allclose(x.pose, y.pose) for x, y in zip(a, b))


def test_missing_or_corrupt_weights_are_one_line_errors(tmp_path):
    with pytest.raises(UserError, match="not found"):
        LearnedGoalSampler.load(tmp_path / "none.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(UserError, match="not a GoalPredictor checkpoint"):
        LearnedGoalSampler.load(bad)
