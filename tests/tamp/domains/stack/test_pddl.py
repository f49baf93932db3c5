"""The stacking task model in PDDL mirrors `options`: every skeleton Fast Downward returns is a legal
option sequence whose symbolic effects are the PDDL facts it predicts, and it reaches the goal."""
from dataclasses import replace

import pytest

pytest.importorskip("unified_planning", reason="the PDDL extra is not installed (pip install -e '.[pddl]')")

from tamp.domains.stack import options  # noqa: E402
from tamp.domains.stack.options import Action, SymbolicState  # noqa: E402
from tamp.domains.stack.pddl import pddl_model  # noqa: E402
from tamp.domains.stack.types import GoalSpec  # noqa: E402
from tamp.pddl.planner import Binding, SkeletonPlanner  # noqa: E402
from tests.conftest import make_problem  # noqa: E402

BLOCKS = ("red", "blue", "yellow", "green")


def skeleton_checks(model, start: SymbolicState, skeleton, goal) -> None:
    s = start
    for step in skeleton:
        assert model.facts(s) == step.before
        assert step.option in options.legal_actions(s)
        s = options.apply(s, step.option)
        assert model.facts(s) == step.after, step.option
    assert options.goal_reached(s, goal)


@pytest.mark.parametrize("goal, length", [(GoalSpec(any_stack=2), 2), (GoalSpec(any_stack=4), 6),
                                          (GoalSpec(on=(("red", "blue"), ("green", "red"))), 4)])
def test_fast_downward_skeletons_are_legal_option_sequences_that_reach_the_goal(goal, length):
    model = pddl_model(replace(make_problem(), goal=goal))
    start = SymbolicState(BLOCKS, frozenset())
    skeleton = SkeletonPlanner(model, model.facts(start), engine="fast-downward").plan([])
    assert len(skeleton) == length
    skeleton_checks(model, start, skeleton, goal)


def test_a_skeleton_from_a_tower_unstacks_what_covers_a_goal_block():
    goal = GoalSpec(on=(("blue", "red"),))
    model = pddl_model(replace(make_problem(), goal=goal))
    start = SymbolicState(BLOCKS, frozenset({("yellow", "blue")}))  # yellow sits on blue
    skeleton = SkeletonPlanner(model, model.facts(start), engine="fast-downward").plan([])
    assert skeleton[0].action == "unstack" and skeleton[0].option == Action("pick", "yellow")
    skeleton_checks(model, start, skeleton, goal)


def test_a_blocked_place_is_planned_again_only_from_another_state():
    goal = GoalSpec(on=(("red", "blue"),))
    model = pddl_model(replace(make_problem(), goal=goal))
    start = SymbolicState(BLOCKS, frozenset())
    planner = SkeletonPlanner(model, model.facts(start), engine="fast-downward")
    first = planner.plan([])
    assert [s.option for s in first] == [Action("pick", "red"), Action("place", "red", "blue")]
    second = planner.plan([Binding(first[1].before, first[1].action, first[1].args)])
    assert second[-1].option == Action("place", "red", "blue") and second[-1].before != first[1].before
    skeleton_checks(model, start, second, goal)


def test_blocking_the_only_way_to_a_three_block_tower_leaves_no_skeleton():
    goal = GoalSpec(on=(("red", "blue"), ("yellow", "red")))
    model = pddl_model(replace(make_problem(spots=((-0.54, -0.2), (-0.46, 0.1), (-0.38, -0.1))), goal=goal))
    start = SymbolicState(("red", "blue", "yellow"), frozenset())
    planner = SkeletonPlanner(model, model.facts(start), engine="fast-downward")
    first = planner.plan([])
    skeleton_checks(model, start, first, goal)
    place = next(s for s in first if s.option == Action("place", "red", "blue"))
    assert planner.plan([Binding(place.before, place.action, place.args)]) is None


def test_a_learned_obstruction_puts_the_move_of_its_object_before_the_pick_it_blocks():
    """A blocks world: with `obstructs(blocker, a)` assumed, the skeleton picks the blocker before a (and
    picking the blocker frees a); a problem without surfaces has no obstructions to learn."""
    from tamp.domains.stack.problem import parse_stack
    from tests.tamp.domains.stack.test_blocksworld import BLOCKER, world

    p = parse_stack(world([{"name": "a", "size": 0.045, "on": "table_nx", "position": [-0.5, 0.0]},
                           {"name": "blocker", "size": BLOCKER, "on": "table_nx", "position": [-0.5, 0.07]}],
                          {"on": [["a", "table_py"], ["blocker", "table_nx"]]}), "<w>", 0)
    model = pddl_model(p)
    start = SymbolicState(("a", "blocker"), frozenset(), surfaces=p.surface_names,
                          on_surface=frozenset({("a", "table_nx"), ("blocker", "table_nx")}), boxes=frozenset({"blocker"}))
    planner = SkeletonPlanner(model, model.facts(start), engine="fast-downward")
    assert [s.option for s in planner.plan([])] == [Action("pick", "a"), Action("place", "a", "table_py")]
    assert model.obstructs("blocker", Action("place", "a", "table_py")) is None
    planner.assume([model.obstructs("blocker", Action("pick", "a"))])
    skeleton = planner.plan([])
    assert [s.option for s in skeleton] == [Action("pick", "blocker"), Action("place", "blocker", "table_nx"),
                                            Action("pick", "a"), Action("place", "a", "table_py")]
    skeleton_checks(model, start, skeleton, p.goal)
    assert pddl_model(make_problem()).obstructs is None


def test_a_block_learned_out_of_reach_is_moved_before_anything_is_placed_on_it():
    """A blocks world: with `outofreach(a)` assumed, the skeleton moves a (back onto its own table, nearer) before
    b goes on it; only a place's own target can be out of reach."""
    from tamp.domains.stack.problem import parse_stack
    from tests.tamp.domains.stack.test_blocksworld import world

    p = parse_stack(world([{"name": "a", "size": 0.045, "on": "table_nx", "position": [-0.7, 0.2]},
                           {"name": "b", "size": 0.045, "on": "table_py", "position": [0.0, 0.5]}],
                          {"on": [["b", "a"], ["a", "table_nx"]]}), "<w>", 0)
    model = pddl_model(p)
    start = SymbolicState(("a", "b"), frozenset(), surfaces=p.surface_names,
                          on_surface=frozenset({("a", "table_nx"), ("b", "table_py")}))
    planner = SkeletonPlanner(model, model.facts(start), engine="fast-downward")
    assert [s.option for s in planner.plan([])] == [Action("pick", "b"), Action("place", "b", "a")]
    place = Action("place", "b", "a")
    assert model.obstructs("a", Action("place", "b", "table_nx")) is None  # a surface picks its spots in reach
    planner.assume([model.obstructs("a", place)])
    skeleton = planner.plan([])
    assert [s.option for s in skeleton] == [Action("pick", "a"), Action("place", "a", "table_nx"),
                                            Action("pick", "b"), place]
    skeleton_checks(model, start, skeleton, p.goal)
