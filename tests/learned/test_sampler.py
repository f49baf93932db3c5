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


class OwnSensesOnly:
    """An observation that records which of its fields are read and has nothing else to offer: no object
    poses, no world state (a sampler that asked for one would meet an AttributeError)."""

    FIELDS = ("image", "ee_pose", "gripper", "q", "prev_label")

    def __init__(self, obs: Observation) -> None:
        self._obs, self.read = obs, set()

    def __getattr__(self, name):
        if name not in OwnSensesOnly.FIELDS:
            raise AttributeError(f"a sampler observation has no {name!r}")
        self.read.add(name)
        return getattr(self._obs, name)


def test_learned_sampler_follows_the_protocol_without_the_true_state(tiny):
    """It reads the camera image and the robot's own state only, and what it proposes follows the image."""
    s = LearnedGoalSampler.load(tiny, images=True)
    assert isinstance(s, GoalSampler)
    obs = OwnSensesOnly(observation())
    props = s.propose(obs, Action("pick", "red"), k=6)
    prior, value = s.prior(obs), s.value(obs)
    assert "image" in obs.read and obs.read <= set(OwnSensesOnly.FIELDS), obs.read
    assert len(props) == 6
    assert all(p.pose.shape == (4, 4) and p.image.shape == (64, 64, 3) for p in props)
    assert all(np.allclose(p.pose[:3, :3] @ p.pose[:3, :3].T, np.eye(3), atol=1e-5) for p in props)  # rotations
    assert len({np.round(p.pose[:3, 3], 6).tobytes() for p in props}) > 1  # k distinct hypotheses, not one repeated
    assert all(0.0 <= p.score <= 1.0 for p in props)
    assert [p.score for p in props] == sorted((p.score for p in props), reverse=True)
    # at the start nothing is held: the prior covers the picks only (tests/learned/test_prior.py: after a pick)
    assert set(prior) == {Action("pick", b) for b in ("red", "blue", "yellow", "green")}
    assert all(v >= 0 for v in prior.values()) and abs(sum(prior.values()) - 1.0) <= 1e-6
    assert 0.0 <= value <= 1.0
    other = observation()
    other = Observation(image=255 - other.image, ee_pose=other.ee_pose, gripper=other.gripper, q=other.q)
    moved = LearnedGoalSampler.load(tiny, images=True).propose(other, Action("pick", "red"), k=6)
    assert not np.allclose([p.pose for p in props], [p.pose for p in moved], atol=1e-4)  # another image, other goals
    assert abs(LearnedGoalSampler.load(tiny).value(other) - value) > 1e-6


def test_same_seed_same_proposals(tiny):
    """The same seed and observation give the same proposals; another seed (the transforms' noise) or
    another observation gives others, so a constant output fails."""
    def poses(seed, obs, action=Action("place", "red", "blue")):
        return np.array([p.pose for p in LearnedGoalSampler.load(tiny, seed=seed).propose(obs, action, 4)])

    a, b = poses(3, observation()), poses(3, observation())
    assert np.array_equal(a, b)
    assert not np.allclose(a, poses(4, observation()), atol=1e-5)
    o = observation()
    turned = Observation(image=o.image, ee_pose=o.ee_pose + np.array([0.1, -0.1, 0.05, 0.0, 0.0, 0.5]),
                         gripper=o.gripper, q=o.q)
    assert not np.allclose(a, poses(3, turned), atol=1e-5)
    assert not np.allclose(a, poses(3, observation(), Action("pick", "red")), atol=1e-5)


def test_images_are_decoded_only_when_asked_and_change_no_pose_or_score(tiny):
    plain = LearnedGoalSampler.load(tiny, seed=5).propose(observation(), Action("pick", "blue"), 8)
    imaged = LearnedGoalSampler.load(tiny, seed=5, images=True).propose(observation(), Action("pick", "blue"), 8)
    assert all(p.image is None for p in plain) and all(p.image.shape == (64, 64, 3) for p in imaged)
    assert all(np.allclose(a.pose, b.pose, atol=1e-6) and abs(a.score - b.score) < 1e-6 for a, b in zip(plain, imaged))


def test_proposals_of_many_options_in_one_pass_equal_asking_one_by_one(tiny):
    actions = [Action("pick", "red"), Action("pick", "green"), Action("pick", "yellow")]
    together = LearnedGoalSampler.load(tiny, seed=2).propose_many(observation(), actions, 8)
    one_by_one = LearnedGoalSampler.load(tiny, seed=2)
    for a in actions:
        single = one_by_one.propose(observation(), a, 8)
        assert len(together[a]) == len(single) == 8
        assert all(np.allclose(x.pose, y.pose, atol=1e-5) and abs(x.score - y.score) < 1e-5
                   for x, y in zip(together[a], single)), a


def test_an_observation_is_encoded_once_for_its_prior_value_and_every_proposal(tiny, monkeypatch):
    s = LearnedGoalSampler.load(tiny)
    calls = []
    encode = s.runtime.encode
    monkeypatch.setattr(s.runtime, "encode", lambda *a: calls.append(1) or encode(*a))
    obs = observation()
    s.prior(obs), s.value(obs), s.propose(obs, Action("pick", "red"), 4)
    s.propose_many(obs, [Action("pick", "blue"), Action("pick", "green")], 4)
    assert len(calls) == 1
    s.value(observation())  # another object with the same content: found by content
    assert len(calls) == 1
    other = observation()
    other.image[0, 0] ^= 1
    s.value(other)
    assert len(calls) == 2


def test_the_thread_policy_is_set_when_the_sampler_is_built_and_can_be_overridden(tiny, monkeypatch):
    from learned.runtime import planning_threads

    LearnedGoalSampler.load(tiny, threads=2)
    assert torch.get_num_threads() == 2
    LearnedGoalSampler.load(tiny)
    assert torch.get_num_threads() == 1  # the default for small planning batches
    monkeypatch.setenv("TAMP_TORCH_THREADS", "0")
    assert planning_threads() is None  # 0: leave torch alone
    monkeypatch.setenv("TAMP_TORCH_THREADS", "many")
    with pytest.raises(UserError, match="TAMP_TORCH_THREADS"):
        planning_threads()


def test_missing_or_corrupt_weights_are_one_line_errors(tmp_path):
    with pytest.raises(UserError, match="not found"):
        LearnedGoalSampler.load(tmp_path / "none.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(UserError, match="not a GoalPredictor checkpoint"):
        LearnedGoalSampler.load(bad)


def test_an_unloadable_weights_file_is_one_line_naming_it(tiny, tmp_path):
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(tiny.read_bytes()[:5000])
    foreign = tmp_path / "foreign.pt"
    torch.save({"config": {}, "state_dict": {}, "model": torch.nn.Linear(2, 2)}, foreign)  # not weights-only
    for path in (truncated, foreign):
        with pytest.raises(UserError) as info:
            LearnedGoalSampler.load(path)
        text = str(info.value)
        assert text.startswith(f"{path}: not a GoalPredictor checkpoint") and "\n" not in text, text
        assert "\x1b" not in text and len(text) < len(str(path)) + 250, text


NAV_VOCAB = ("none", "investigate(barrel):drive", "investigate(barricade):drive", "investigate(pylon):drive",
             "investigate(block):drive")


def save_tiny(path, vocab, **extra):
    torch.manual_seed(0)
    save_checkpoint(GoalPredictor(get_config("tiny", num_labels=len(vocab))), path, vocabulary=list(vocab), **extra)
    return path


def test_weights_of_another_domain_are_refused_at_load_naming_the_file_and_both_domains(tiny, tmp_path):
    nav = save_tiny(tmp_path / "nav.pt", NAV_VOCAB)  # an older file: no stored domain, its vocabulary tells
    with pytest.raises(UserError) as info:
        LearnedGoalSampler.load(nav, domain="stack")
    assert str(info.value) == (f"{nav}: weights of the 'navigate' domain (by their label vocabulary), not of the "
                               "'stack' domain; use that domain's weights")
    with pytest.raises(UserError, match=r"weights of the 'stack' domain .by their label vocabulary., not of the 'navigate'"):
        LearnedGoalSampler.load(tiny, domain="navigate")
    assert LearnedGoalSampler.load(nav, domain="navigate").domain == "navigate"
    stored = save_tiny(tmp_path / "stored.pt", VOCAB, domain="navigate")  # the file's own word comes first
    with pytest.raises(UserError, match=r"stored.pt: weights of the 'navigate' domain .as the file says., not of the 'stack'"):
        LearnedGoalSampler.load(stored, domain="stack")
    odd = save_tiny(tmp_path / "odd.pt", ("none", "fly(kite):up"))
    with pytest.raises(UserError, match=r"odd.pt: weights of no known domain"):
        LearnedGoalSampler.load(odd, domain="stack")


def stack_problem(colors, goal):
    from tamp.problem import problem_from_dict

    blocks = [{"name": c, "position": [-0.46 + 0.1 * (i % 2), -0.2 + 0.1 * i]} for i, c in enumerate(colors)]
    return problem_from_dict({"robot": {"start_q": [0.3, -1.33, -1.8, -0.27, 1.5, 1.6]}, "blocks": blocks,
                              "goal": goal}, source="mem.yaml")


def test_a_problem_with_objects_the_weights_were_not_trained_on_is_refused(tiny):
    s = LearnedGoalSampler.load(tiny)
    s.check_problem(stack_problem(["red", "blue", "green"], {"on": ["red", "blue"]}))  # a subset is fine
    with pytest.raises(UserError) as info:
        s.check_problem(stack_problem(["red", "purple"], {"on": ["purple", "red"]}))
    assert str(info.value) == (f"mem.yaml: the learned sampler's weights ({tiny}) were not trained on object 'purple' "
                               "(they know red, blue, yellow, green); use a problem of those objects, --weights stack_broad or "
                               "stack_hue or stack_prompted (shipped models that name objects by colour), or --sampler geometric")
    # also when the goal does not need it: the search tries every legal option sooner or later
    with pytest.raises(UserError, match="not trained on objects 'purple', 'white'"):
        s.check_problem(stack_problem(["red", "blue", "purple", "white"], {"on": ["red", "blue"]}))


def test_solve_refuses_such_a_problem_before_planning(tiny):
    from tamp.solver import solve

    with pytest.raises(UserError, match="not trained on object 'purple'"):
        solve(stack_problem(["red", "purple"], {"on": ["purple", "red"]}), LearnedGoalSampler.load(tiny),
              world=object())  # the world is never used: refused before the search


def test_a_stack_random_world_with_unseen_colours_is_refused_in_one_line(tiny):
    """stack_random's vocabulary lists its whole palette: the 4-colour weights refuse every world of the
    file (held-out colours and training colours they never saw), naming the colours, never a traceback."""
    from tamp.problem import load_problem

    s = LearnedGoalSampler.load(tiny)
    for split in ("train", "test"):
        with pytest.raises(UserError) as info:
            s.check_problem(load_problem("stack_random", seed=3, split=split))
        text = str(info.value)
        assert "\n" not in text and text.endswith("or --sampler geometric")
        assert "not trained on objects 'orange', 'purple', 'white', 'black', 'cyan', 'magenta'" in text


# ---- the ONNX Runtime export ---------------------------------------------------------------------

def test_the_onnx_export_proposes_what_torch_proposes(tiny, tmp_path):
    pytest.importorskip("onnx")
    import shutil

    from learned.export import export

    weights = tmp_path / "model.pt"
    shutil.copy(tiny, weights)
    export(weights)
    onnx_run = LearnedGoalSampler.load(weights, seed=4)
    torch_run = LearnedGoalSampler.load(weights, seed=4, runtime="torch")
    assert type(onnx_run.runtime).__name__ == "OnnxRuntime" and type(torch_run.runtime).__name__ == "TorchRuntime"
    actions = [Action("pick", "red"), Action("place", "red", "blue")]
    a, b = onnx_run.propose_many(observation(), actions, 8), torch_run.propose_many(observation(), actions, 8)
    for act in actions:
        assert all(np.allclose(x.pose, y.pose, atol=1e-5) and abs(x.score - y.score) < 1e-5 for x, y in zip(a[act], b[act]))
    assert abs(onnx_run.value(observation()) - torch_run.value(observation())) < 1e-5
    pa, pb = onnx_run.prior(observation()), torch_run.prior(observation())
    assert max(abs(pa[k] - pb[k]) for k in pa) < 1e-5
    # images need torch: asking for them picks the torch runtime
    assert type(LearnedGoalSampler.load(weights, images=True).runtime).__name__ == "TorchRuntime"


def test_a_stale_export_is_not_used_and_a_missing_one_is_a_one_line_error(tiny, tmp_path):
    pytest.importorskip("onnx")
    import shutil

    from learned.export import export

    weights = tmp_path / "model.pt"
    shutil.copy(tiny, weights)
    export(weights)
    save_tiny(weights, VOCAB, note="retrained")  # new weights, the old export beside them
    assert type(LearnedGoalSampler.load(weights).runtime).__name__ == "TorchRuntime"
    with pytest.raises(UserError, match=r"model.pt: no usable ONNX export of these weights"):
        LearnedGoalSampler.load(weights, runtime="onnx")
    with pytest.raises(UserError, match="unknown runtime 'jax'"):
        LearnedGoalSampler.load(weights, runtime="jax")


def test_the_shipped_weights_plan_on_onnx_runtime_without_importing_torch():
    import subprocess
    import sys

    code = ("import sys; from learned import LearnedGoalSampler; s = LearnedGoalSampler.load(); "
            "print(type(s.runtime).__name__, 'torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["OnnxRuntime", "False"]
