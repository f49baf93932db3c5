"""CompositeSampler: proposals from one sampler, prior and value from another, each with what it needs."""
import numpy as np

from tamp import protocol
from tamp.composite import CompositeSampler
from tamp.protocol import GoalProposal, Truth
from tamp.state import Observation

OBS = Observation(None, np.zeros(6), 0.0, np.zeros(6))
TRUTH = Truth("state", "symbolic", "problem")


class Proposer:
    """Needs the truth for its proposals; has no prior worth the name."""

    needs_image, needs_truth = False, True

    def propose(self, obs, action, k, *, truth):
        assert truth is TRUTH
        return [GoalProposal(np.eye(4), 0.0, 1.0)] * k

    def prior(self, obs):
        raise AssertionError("the composite must not ask the proposer for a prior")

    def value(self, obs):
        raise AssertionError("the composite must not ask the proposer for a value")


class Scorer:
    """Reads the image for its prior and value (like the learned sampler), proposes nothing."""

    needs_image = True

    def propose(self, obs, action, k):
        raise AssertionError("the composite must not ask the scorer for proposals")

    def prior(self, obs):
        return {"a": 0.7, "b": 0.3}

    def value(self, obs):
        return 0.25


class Batched(Scorer):
    def propose_many(self, obs, actions, k):
        return {a: [GoalProposal(np.eye(4), 1.0, 0.5)] * k for a in actions}


def test_each_call_goes_to_its_part_with_what_that_part_needs():
    s = CompositeSampler(Proposer(), Scorer())
    assert (s.needs_image, s.needs_truth, s.ranks_with_truth) == (True, True, False)
    assert len(protocol.propose(s, OBS, "a", 3, lambda: TRUTH)) == 3
    assert protocol.prior(s, OBS, lambda: TRUTH) == {"a": 0.7, "b": 0.3}
    assert protocol.value(s, OBS, lambda: TRUTH) == 0.25
    assert s.propose_many is None  # the proposer has no batched call: the search asks option by option
    assert set(protocol.propose_all(s, OBS, ["a", "b"], 2, lambda: TRUTH)) == {"a", "b"}


def test_a_batched_proposer_keeps_its_batched_call():
    s = CompositeSampler(Batched(), Scorer())
    out = protocol.propose_all(s, OBS, ["a", "b"], 2, lambda: TRUTH)
    assert set(out) == {"a", "b"} and all(p.gripper == 1.0 for ps in out.values() for p in ps)


def test_the_heuristic_baseline_solves_a_stacking_problem():
    from tamp.problem import load_problem
    from tamp.solver import solve

    r = solve(load_problem("stack_obstacle", seed=1), "heuristic", seed=1, plan_time_limit_s=60)
    assert r.success, r.reason
    assert r.sampler == "heuristic"


class _Primary:
    """Proposes for the option "mine" only, never reads the truth."""

    ranked = True

    def propose(self, obs, action, k, skip=0):
        return [f"primary:{action}:{skip}"] * k

    def prior(self, obs):
        return {"mine": 1.0}

    def value(self, obs):
        return 0.25


class _Fallback:
    needs_truth = True

    def __init__(self) -> None:
        self.truths = []

    def propose(self, obs, action, k, truth=None):
        self.truths.append(truth)
        return [f"fallback:{action}"] * k

    def prior(self, obs):
        return {}

    def value(self, obs):
        return 0.9


def test_a_cover_sampler_hands_the_options_its_primary_cannot_propose_to_the_fallback_alone():
    from tamp.composite import CoverSampler

    fallback = _Fallback()
    s = CoverSampler(_Primary(), fallback, covers=lambda a: a == "mine")
    assert s.needs_truth and s.ranked  # the search passes the truth: only the fallback gets it
    assert s.propose("obs", "mine", 2, truth="T", skip=3) == ["primary:mine:3"] * 2 and fallback.truths == []
    assert s.propose("obs", "table", 1, truth="T") == ["fallback:table"] and fallback.truths == ["T"]
    both = s.propose_many("obs", ["table", "mine"], 1, truth="T")
    assert list(both) == ["table", "mine"] and both["mine"] == ["primary:mine:0"] and both["table"] == ["fallback:table"]
    assert s.prior("obs") == {"mine": 1.0} and s.value("obs") == 0.25  # the primary's, not the fallback's
    assert s.fallback_options == {"table"}
