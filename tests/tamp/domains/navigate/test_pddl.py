"""Navigation through the PDDL search: the model's skeleton drives to the goal object, a failed
drive is planned around through another object, and a solve with --search pddl verifies."""
import pytest

pytest.importorskip("unified_planning", reason="the PDDL extra is not installed (pip install -e '.[pddl]')")

from tamp.domains.navigate.pddl import pddl_model  # noqa: E402
from tamp.domains.navigate.task import Investigate, NavSymbolic  # noqa: E402
from tamp.pddl.planner import Binding, SkeletonPlanner  # noqa: E402
from tamp.solver import solve  # noqa: E402


def test_the_skeleton_drives_to_the_goal_and_a_failed_drive_goes_through_another_object(nav_problem):
    model = pddl_model(nav_problem)
    start = NavSymbolic(nav_problem.object_names, None)
    planner = SkeletonPlanner(model, model.facts(start), engine="fast-downward")
    first = planner.plan([])
    assert [s.option for s in first] == [Investigate("barrel")]
    second = planner.plan([Binding(first[0].before, first[0].action, first[0].args)])
    assert len(second) == 2 and second[0].option != Investigate("barrel") and second[1].option == Investigate("barrel")
    assert second[1].after == model.facts(NavSymbolic(nav_problem.object_names, "barrel"))


def test_a_navigation_solve_through_the_pddl_search_verifies(nav_problem, nav_world):
    r = solve(nav_problem, "geometric", seed=0, world=nav_world, search="pddl")
    assert r.success, r.reason
    assert r.plan.options == (Investigate("barrel"),) and r.search.engine == "fast-downward"
