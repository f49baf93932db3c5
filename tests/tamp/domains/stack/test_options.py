"""The task model: vocabulary, preconditions, effects, goal test, option graph."""
import networkx as nx
import pytest

from tamp.domains.stack.options import (Action, SymbolicState, all_actions, apply, goal_reached, label_vocabulary, legal_actions,
                          option_graph)
from tamp.domains.stack.types import GoalSpec

BLOCKS = ("red", "blue", "yellow", "green")


def test_vocabulary_has_36_labels_for_four_colours_plus_none():
    vocab = label_vocabulary(BLOCKS)
    assert vocab[0] == "none" and len(vocab) == 37 and len(set(vocab)) == 37
    assert "pick(red):close_gripper" in vocab and "place(on=blue):align_with_stack_again" in vocab
    assert len(label_vocabulary(BLOCKS + ("white",))) == 1 + 9 * 5


def test_preconditions_and_effects():
    s = SymbolicState(BLOCKS, frozenset())
    assert set(legal_actions(s)) == {Action("pick", b) for b in BLOCKS}
    s = apply(s, Action("pick", "red"))
    assert s.held == "red"
    assert set(legal_actions(s)) == {Action("place", "red", t) for t in ("blue", "yellow", "green")}
    with pytest.raises(ValueError):
        apply(s, Action("pick", "blue"))
    s = apply(s, Action("place", "red", "blue"))
    assert s.on == {("red", "blue")} and s.held is None
    assert Action("pick", "blue") not in legal_actions(s)  # red is on it
    assert s.towers() == [["blue", "red"], ["yellow"], ["green"]] or sorted(map(tuple, s.towers())) == sorted(
        [("blue", "red"), ("yellow",), ("green",)])


def test_goal_test():
    s = SymbolicState(BLOCKS, frozenset({("red", "blue")}))
    assert goal_reached(s, GoalSpec(any_stack=2))
    assert not goal_reached(s, GoalSpec(any_stack=3))
    assert goal_reached(s, GoalSpec(on=(("red", "blue"),)))
    assert not goal_reached(s, GoalSpec(on=(("blue", "red"),)))
    assert not goal_reached(SymbolicState(BLOCKS, s.on, held="green"), GoalSpec(any_stack=2))


def test_option_graph_connects_every_option():
    g = option_graph(BLOCKS)
    assert set(g.nodes) == set(label_vocabulary(BLOCKS))
    for a in all_actions(BLOCKS):
        labels = a.labels()
        assert all(g.has_edge(u, v) for u, v in zip(labels, labels[1:]))
    assert nx.has_path(g, "none", "place(on=green):done")
    assert not g.has_edge("pick(red):lift", "place(on=red):align_with_stack")


def test_action_validation_and_names():
    assert str(Action("place", "red", "blue")) == "place(red,on=blue)"
    with pytest.raises(ValueError):
        Action("place", "red")
    with pytest.raises(ValueError):
        Action("push", "red")


def test_goal_facts_name_each_fact_of_the_goal_and_whether_it_holds():
    from tamp.domains.stack.options import SymbolicState, goal_facts
    from tamp.domains.stack.types import GoalSpec

    s = SymbolicState(("red", "blue", "green"), frozenset({("blue", "green")}))
    goal = GoalSpec(on=(("red", "blue"), ("blue", "green")), any_stack=3)
    assert goal_facts(s, goal) == {"on(red, blue)": False, "on(blue, green)": True, "a tower of 3": False}
    stacked = SymbolicState(("red", "blue", "green"), frozenset({("blue", "green"), ("red", "blue")}))
    assert all(goal_facts(stacked, goal).values())
