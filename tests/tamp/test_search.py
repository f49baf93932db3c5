"""The search hands a node's one observation to every sampler call there, and batches a node's proposals."""
from collections import defaultdict

from tamp.domains.stack.samplers import GeometricGoalSampler
from tamp.problem import load_problem
from tamp.solver import solve


class Spy(GeometricGoalSampler):
    """The geometric sampler, recording which observation object each call got (and it wants images)."""

    needs_image = True

    def __init__(self, batched: bool) -> None:
        super().__init__(seed=0)
        self.calls = defaultdict(list)
        if batched:
            self.propose_many = self._propose_many

    def propose(self, obs, action, k, *, truth):
        self.calls["propose"].append(obs)
        return super().propose(obs, action, k, truth=truth)

    def _propose_many(self, obs, actions, k, *, truth):
        self.calls["propose_many"].append((obs, tuple(actions)))
        return {a: super(Spy, self).propose(obs, a, k, truth=truth) for a in actions}

    def prior(self, obs):
        self.calls["prior"].append(obs)
        return super().prior(obs)

    def value(self, obs):
        self.calls["value"].append(obs)
        return super().value(obs)


def test_one_observation_per_node_serves_its_value_prior_and_proposals():
    spy = Spy(batched=False)
    r = solve(load_problem("stack_obstacle", seed=2), spy, seed=2)
    assert r.success, r.reason
    value_obs = {id(o) for o in spy.calls["value"]}  # one value per node, asked when the node is made
    assert len(value_obs) == len(spy.calls["value"])
    prior_obs = {id(o) for o in spy.calls["prior"]}  # the node's own observation again when it is expanded
    assert prior_obs <= value_obs and len(prior_obs) == len(spy.calls["prior"])
    assert {id(o) for o in spy.calls["propose"]} <= prior_obs  # and for every option's proposals


def test_a_sampler_with_propose_many_gets_each_nodes_options_in_one_call():
    spy = Spy(batched=True)
    r = solve(load_problem("stack_obstacle", seed=2), spy, seed=2)
    assert r.success, r.reason
    batches = spy.calls["propose_many"]
    assert batches and all(len(actions) >= 2 for _, actions in batches)  # every legal option of the node at once
    assert len({id(o) for o, _ in batches}) == len(batches)  # one batch per node
    assert not spy.calls["propose"]  # no option asked alone (every first round came in a batch)


def test_an_untried_option_counts_as_its_nodes_value_less_the_first_play_reduction():
    from tamp.search import MCTS, SearchConfig, _Edge, _Node

    search = MCTS.__new__(MCTS)  # only _puct is exercised: it reads the config alone
    node = _Node(state=None, symbolic=None, depth=0, terminal=False, value=0.6, visits=3)
    tried, untried = _Edge("a", prior=0.5, visits=1, value_sum=0.5), _Edge("b", prior=0.5)
    bonus = lambda e: 1.5 * 0.5 * 2.0 / (1 + e.visits)  # noqa: E731 - c_puct * prior * sqrt(N + 1) / (1 + n)
    for fpu in (0.0, 0.3):
        search.cfg = SearchConfig(fpu_reduction=fpu, c_puct=1.5)
        assert abs(search._puct(node, untried) - (0.6 - fpu + bonus(untried))) < 1e-12
        assert abs(search._puct(node, tried) - (0.5 + bonus(tried))) < 1e-12
