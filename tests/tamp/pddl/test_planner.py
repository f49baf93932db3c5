"""Skeleton planning: failed bindings re-route the skeleton, the prior's costs order it, and pyperplan
(the fallback without Fast Downward) returns skeletons as valid as Fast Downward's."""
import math
import sys

import pytest

pytest.importorskip("unified_planning", reason="the PDDL extra is not installed (pip install -e '.[pddl]')")

from tamp.domains.stack import options  # noqa: E402
from tamp.domains.stack.options import Action, SymbolicState  # noqa: E402
from tamp.domains.stack.pddl import pddl_model  # noqa: E402
from tamp.pddl.focused import prior_costs  # noqa: E402
from tamp.pddl.planner import Binding, SkeletonPlanner  # noqa: E402
from tests.conftest import make_problem  # noqa: E402

START = SymbolicState(("red", "blue", "yellow", "green"), frozenset())


@pytest.fixture(scope="module")
def model():
    return pddl_model(make_problem())  # goal: any stack of 2


def reaches_goal(skeleton) -> bool:
    s = START
    for step in skeleton:
        s = options.apply(s, step.option)
    return options.goal_reached(s, make_problem().goal)


@pytest.mark.parametrize("engine", ["fast-downward", "pyperplan"])
def test_a_failed_binding_makes_the_planner_choose_another_skeleton(model, engine):
    planner = SkeletonPlanner(model, model.facts(START), engine=engine)
    first = planner.plan([])
    assert reaches_goal(first)
    failed = Binding(first[1].before, first[1].action, first[1].args)
    second = planner.plan([failed])
    assert reaches_goal(second)
    # the failed option is never taken again in the state it failed in
    assert not any(s.before == failed.state and (s.action, s.args) == (failed.action, failed.args) for s in second)
    assert [s.option for s in second] != [s.option for s in first]


def test_the_prior_orders_the_skeletons_through_action_costs(model):
    prior = {a: 0.01 for a in options.all_actions(START.blocks)}
    prior[Action("pick", "yellow")] = 0.5
    prior[Action("place", "yellow", "red")] = 0.4
    skeleton = SkeletonPlanner(model, model.facts(START), prior_costs(prior), engine="fast-downward").plan([])
    assert [s.option for s in skeleton] == [Action("pick", "yellow"), Action("place", "yellow", "red")]


def test_prior_costs_are_one_for_the_likeliest_option_and_grow_with_its_log_odds():
    costs = prior_costs({"a": 0.5, "b": 0.5 / math.e, "c": 0.0})
    assert costs["a"] == 1 and costs["b"] == 3 and costs["c"] == 21
    assert prior_costs({}) == {}


def test_without_fast_downward_the_planner_falls_back_to_pyperplan(model, monkeypatch):
    from tamp.pddl import require_planners
    from tamp.pddl.planner import default_engine

    monkeypatch.setitem(sys.modules, "up_fast_downward", None)  # import up_fast_downward now fails
    require_planners()  # unified-planning and pyperplan are enough
    assert default_engine() == "pyperplan"
    planner = SkeletonPlanner(model, model.facts(START))
    assert planner.engine == "pyperplan" and reaches_goal(planner.plan([]))


def test_a_big_grounding_plans_with_weighted_a_star_and_greedy_search_takes_over_once_it_runs_out(model, monkeypatch):
    """A big grounding (a blocks world of a dozen objects) keeps the optimal search busy for minutes: the planner
    asks weighted A* on FF; past its slice, greedy FF search, and keeps to it."""
    from tamp.pddl import planner as skeleton_planner

    asked = []
    real = skeleton_planner.solve_fast_downward
    monkeypatch.setattr(skeleton_planner, "solve_fast_downward",
                        lambda p, search, timeout_s: asked.append(search) or real(p, search, timeout_s))
    monkeypatch.setattr(skeleton_planner, "SMALL_GROUNDING", 0)  # this model counts as big
    planner = SkeletonPlanner(model, model.facts(START), engine="fast-downward")
    assert reaches_goal(planner.plan([], timeout_s=60)) and not planner.greedy
    assert asked == ["lazy_wastar([ff()],w=2,preferred=[ff()])"]  # weighted A* on FF, w = 2: the search itself
    monkeypatch.setattr(skeleton_planner, "BIG_SLICE_S", 1e-3)  # no search finishes in a millisecond
    assert reaches_goal(planner.plan([], timeout_s=60)) and planner.greedy and not planner.timed_out
    assert reaches_goal(planner.plan([], timeout_s=60))
    assert asked[1:] == [skeleton_planner.FD_BIG, skeleton_planner.FD_GREEDY, skeleton_planner.FD_GREEDY]
    assert "wastar" not in skeleton_planner.FD_GREEDY and "astar" not in skeleton_planner.FD_GREEDY


def test_a_blocks_world_of_eight_objects_is_a_big_grounding_at_the_shipped_threshold(tmp_path):
    """The threshold itself, not a test's setting: the shipped four-table world with four more cubes (eight
    objects, as drake-tamp's smaller sets) grounds past it, so its skeletons come from weighted A*; the default
    scene of four blocks on one table stays below it (the optimal search)."""
    from tamp import make_world
    from tamp.domains.stack.facts import symbolic_state
    from tamp.pddl import planner as skeleton_planner
    from tamp.problem import load_problem
    from tamp.resources import package_path

    text = (package_path("tamp", "problems") / "blocksworld_example.yaml").read_text()
    extra = "".join(f"  - {{name: extra{i}, color: grey, size: 0.045, on: {t}, position: [{x}, {y}]}}\n" for i, (t, x, y)
                    in enumerate([("table_nx", -0.5, 0.25), ("table_px", 0.5, 0.1), ("table_px", 0.5, -0.1),
                                   ("table_py", 0.1, 0.5)]))
    (tmp_path / "big.yaml").write_text(text.replace("goal:", extra + "goal:", 1))
    blocks = load_problem(tmp_path / "big.yaml")
    big, world = pddl_model(blocks), make_world(blocks, render=False)
    facts = big.facts(symbolic_state(world, world.initial_state()))
    assert len(SkeletonPlanner(big, facts, engine="fast-downward").atoms) > skeleton_planner.SMALL_GROUNDING
    small = pddl_model(make_problem())
    assert len(SkeletonPlanner(small, small.facts(START), engine="fast-downward").atoms) <= skeleton_planner.SMALL_GROUNDING


def test_a_small_grounding_is_planned_by_the_optimal_search_alone(model, monkeypatch):
    from tamp.pddl import planner as skeleton_planner

    monkeypatch.setattr(skeleton_planner, "BIG_SLICE_S", 1e-3)
    asked = []
    real = skeleton_planner.solve_fast_downward
    monkeypatch.setattr(skeleton_planner, "solve_fast_downward",
                        lambda p, search, timeout_s: asked.append(search) or real(p, search, timeout_s))
    planner = SkeletonPlanner(model, model.facts(START), engine="fast-downward")
    assert len(planner.atoms) <= skeleton_planner.SMALL_GROUNDING
    assert reaches_goal(planner.plan([], timeout_s=60)) and not planner.greedy
    assert asked == [skeleton_planner.FD_SEARCH] and asked[0].startswith("astar(")


def test_a_plan_call_out_of_time_says_it_timed_out_rather_than_that_no_skeleton_exists(model):
    planner = SkeletonPlanner(model, model.facts(START), engine="fast-downward")
    assert planner.plan([], timeout_s=1e-3) is None and planner.timed_out
    assert reaches_goal(planner.plan([], timeout_s=60)) and not planner.timed_out


def test_an_engine_plan_that_does_not_apply_is_dropped_and_counted(model, monkeypatch):
    """A plan whose step does not apply in the model (a place with nothing held) is no skeleton: `plan`
    returns None and counts it, instead of crashing on the simulator's missing state."""
    from types import SimpleNamespace

    from unified_planning.engines import PlanGenerationResultStatus

    planner = SkeletonPlanner(model, model.facts(START), engine="fast-downward")
    place = next(s for s in planner.plan([]) if s.action.startswith("place"))
    step = SimpleNamespace(action=model.problem.action(place.action),
                           actual_parameters=[SimpleNamespace(object=lambda o=o: model.problem.object(o))
                                              for o in place.args])
    result = SimpleNamespace(status=PlanGenerationResultStatus.SOLVED_SATISFICING, plan=SimpleNamespace(actions=[step]))
    monkeypatch.setattr(planner, "_fast_downward", lambda p, timeout_s: result)
    assert planner.plan([]) is None and planner.inapplicable == 1 and not planner.timed_out


def _engine_failing(planner, monkeypatch, failures: int):
    """Make the planner's first `failures` engine calls end as a crash (INTERNAL_ERROR, with a log line)."""
    from types import SimpleNamespace

    from unified_planning.engines import PlanGenerationResultStatus

    real, calls = planner._fast_downward, []

    def engine(p, timeout_s):
        calls.append(timeout_s)
        if len(calls) <= failures:
            log = [SimpleNamespace(message="translating...\nKilled: out of file descriptors\n")]
            return SimpleNamespace(status=PlanGenerationResultStatus.INTERNAL_ERROR, plan=None, log_messages=log)
        return real(p, timeout_s)

    monkeypatch.setattr(planner, "_fast_downward", engine)
    return calls


def test_an_engine_crash_is_asked_again_once_and_then_plans(model, monkeypatch):
    planner = SkeletonPlanner(model, model.facts(START), engine="fast-downward")
    calls = _engine_failing(planner, monkeypatch, failures=1)
    assert reaches_goal(planner.plan([], timeout_s=60)) and not planner.engine_error and len(calls) == 2


def test_an_engine_that_crashes_twice_says_so_rather_than_that_no_skeleton_exists(model, monkeypatch):
    planner = SkeletonPlanner(model, model.facts(START), engine="fast-downward")
    calls = _engine_failing(planner, monkeypatch, failures=2)
    assert planner.plan([], timeout_s=60) is None and not planner.timed_out and len(calls) == 2
    assert planner.engine_error == "fast-downward ended with INTERNAL_ERROR twice: Killed: out of file descriptors"


def test_fast_downward_keeps_its_task_file_out_of_the_working_folder(model, monkeypatch, tmp_path):
    """Its driver writes ./output.sas by default, where planners run from one folder (two benchmark shards) overwrite
    each other's task. A folder of that name in the working folder makes such a call fail; the planner's does not."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "output.sas").mkdir()
    planner = SkeletonPlanner(model, model.facts(START), engine="fast-downward")
    assert reaches_goal(planner.plan([], timeout_s=60)) and not planner.engine_error
    assert [p.name for p in tmp_path.iterdir()] == ["output.sas"] and not any((tmp_path / "output.sas").iterdir())
