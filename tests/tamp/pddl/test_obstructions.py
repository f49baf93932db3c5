"""Failure-informed skeletons: a goal block boxed in by blockers (no top-down grasp is collision-free) is
picked once the PDDL search has learned which blocker obstructs it and moved that blocker first (without
the obstruction, failed bindings send the planner to move the far blockers, and 30 iterations end first)."""
import pytest

from tamp.domains.stack.problem import parse_stack
from tests.tamp.domains.stack.test_obstruction import boxed_in

pytest.importorskip("unified_planning", reason="the PDDL extra is not installed (pip install -e '.[pddl]')")


def _solve(max_iterations: int):
    from tamp.solver import solve

    return solve(parse_stack(boxed_in(), "<w>", 0), "geometric", seed=0, search="pddl", verify="kinematic",
                 max_iterations=max_iterations)


def test_a_boxed_in_block_is_picked_after_the_blocker_in_its_way_is_moved():
    r = _solve(30)
    assert r.success, r.reason
    options = [str(o) for o in r.plan.options]
    assert options[0] in ("pick(bx)", "pick(by)") and options[2:] == ["pick(a)", "place(a,on=table_py)"]
    assert r.search.obstructions == [(options[0][5:-1], r.plan.options[2])]


def test_a_search_out_of_budget_names_the_obstructions_it_learned():
    r = _solve(8)  # one round of proposals of pick(a), all rejected
    assert not r.success
    assert "learned 1 obstruction: by blocks pick(a)" in r.reason


def test_an_obstruction_that_leaves_no_skeleton_is_taken_back_and_the_search_goes_on(monkeypatch):
    """A wrong guess, here that a stands in the way of its own pick (no plan can clear it), leaves Fast Downward
    no skeleton: the search takes it back, records the failed binding instead, and goes on to the real blocker."""
    import dataclasses

    from tamp import registry

    domain = registry.get_domain("stack")
    calls = []

    def first_wrong(world, root, state, option, failures):
        calls.append(option)
        if len(calls) == 1:
            return (option.block,)
        return domain.obstructions(world, root, state, option, failures)
    monkeypatch.setitem(registry._loaded, "stack", dataclasses.replace(domain, obstructions=first_wrong))
    r = _solve(60)
    assert r.success, r.reason
    assert [str(o) for o in r.plan.options][-2:] == ["pick(a)", "place(a,on=table_py)"]
    assert [(n, str(o)) for n, o in r.search.dropped] == [("a", "pick(a)")]
    assert len(r.search.obstructions) == 1 and r.search.obstructions[0][0] in ("bx", "by")


def test_a_block_whose_tower_would_top_out_of_reach_is_moved_nearer_before_the_place_on_it():
    """a stands 0.76 m out, where the arm still picks it but cannot place b on it: every proposal of that place
    fails IK, the search learns that a is out of reach, and the skeleton moves a nearer on its own table first
    (before, the failed binding left Fast Downward no other skeleton and 60 iterations ran out)."""
    from tamp.solver import solve
    from tests.tamp.domains.stack.test_blocksworld import world

    problem = parse_stack(world([{"name": "a", "size": 0.045, "on": "table_nx", "position": [-0.725, 0.2]},
                                 {"name": "b", "size": 0.045, "on": "table_py", "position": [0.0, 0.5]}],
                                {"on": [["b", "a"], ["a", "table_nx"]]}), "<w>", 0)
    r = solve(problem, "geometric", seed=0, search="pddl", verify="kinematic", max_iterations=60)
    assert r.success, r.reason
    assert [str(o) for o in r.plan.options] == ["pick(a)", "place(a,on=table_nx)", "pick(b)", "place(b,on=a)"]
    assert [(n, str(o)) for n, o in r.search.obstructions] == [("a", "place(b,on=a)")]
