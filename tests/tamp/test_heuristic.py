"""HeuristicScorer: a prior that prefers the options making goal progress, a value from goal progress."""
from tamp.domains.navigate.task import Investigate, NavSymbolic
from tamp.domains.stack.options import Action, SymbolicState
from tamp.heuristic import HeuristicScorer
from tamp.problem import problem_from_dict
from tamp.protocol import Truth

COLORS = ("red", "blue", "green")


def stack_problem(goal):
    blocks = [{"name": c, "position": [-0.46 + 0.1 * (i % 2), -0.2 + 0.1 * i]} for i, c in enumerate(COLORS)]
    return problem_from_dict({"robot": {"start_q": [0.3, -1.33, -1.8, -0.27, 1.5, 1.6]}, "blocks": blocks,
                              "goal": goal}, source="mem.yaml")


def truth(problem, symbolic):
    return Truth(None, symbolic, problem)  # the scorer reads only the symbolic state and the goal


def test_the_prior_prefers_the_pick_and_the_place_that_lead_to_the_goal():
    problem, h = stack_problem({"on": ["red", "blue"]}), HeuristicScorer()
    start = SymbolicState(COLORS, frozenset())
    prior = h.prior(None, truth=truth(problem, start))
    assert set(prior) == {Action("pick", c) for c in COLORS} and abs(sum(prior.values()) - 1) < 1e-9
    assert prior[Action("pick", "red")] > 0.9  # then place(red, on=blue) reaches the goal
    holding = SymbolicState(COLORS, frozenset(), held="red")
    prior = h.prior(None, truth=truth(problem, holding))
    assert max(prior, key=prior.get) == Action("place", "red", "blue")


def test_the_value_grows_as_the_goal_comes_within_fewer_options():
    problem, h = stack_problem({"on": ["red", "blue"]}), HeuristicScorer()
    v = lambda s: h.value(None, truth=truth(problem, s))  # noqa: E731
    start = SymbolicState(COLORS, frozenset())
    right, wrong = SymbolicState(COLORS, frozenset(), held="red"), SymbolicState(COLORS, frozenset(), held="green")
    done = SymbolicState(COLORS, frozenset({("red", "blue")}))
    assert v(done) == 1.0 > v(right) > v(start) > v(wrong) >= 0.0


def test_navigation_prefers_investigating_the_goal_object():
    problem = __import__("tamp.problem", fromlist=["load_problem"]).load_problem("navigate", seed=3)
    objects = tuple(problem.object_names)
    prior = HeuristicScorer().prior(None, truth=truth(problem, NavSymbolic(objects)))
    assert max(prior, key=prior.get) == Investigate(problem.goal.investigate)
