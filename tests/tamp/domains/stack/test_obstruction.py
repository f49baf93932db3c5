"""The obstruction finder: of the objects near a block whose every top-down grasp collides, it names one whose
removal frees a grasp (not a far one), nothing for a block in the open, and no fact once the block has moved."""
from dataclasses import replace

import numpy as np
import pytest

from tamp.domains.stack import facts, obstruction, samplers
from tamp.domains.stack.options import Action
from tamp.domains.stack.problem import parse_stack
from tamp.plan import Refinement, SearchStats
from tamp.protocol import Truth
from tamp.registry import get_domain
from tests.tamp.domains.stack.test_blocksworld import BLOCKER, world

PICK = Action("pick", "a")


def boxed_in(gap: float = 0.07) -> dict:
    """Block a on table_nx with a blocker `gap` m away on +x and one on +y (at 7 cm every top-down grasp of a
    touches one of them), two more blockers 25 cm away; the goal moves a and keeps the near blockers on table_nx."""
    blocks = [{"name": "a", "size": 0.045, "on": "table_nx", "position": [-0.5, 0.0]},
              {"name": "bx", "size": BLOCKER, "on": "table_nx", "position": [-0.5 + gap, 0.0]},
              {"name": "by", "size": BLOCKER, "on": "table_nx", "position": [-0.5, gap]}]
    blocks += [{"name": f"far{i}", "size": BLOCKER, "on": "table_nx", "position": [-0.7 + 0.1 * i, -0.25]}
               for i in range(2)]
    return world(blocks, {"on": [["a", "table_py"], ["bx", "table_nx"], ["by", "table_nx"]]})


@pytest.fixture(scope="module")
def scene():
    problem = parse_stack(boxed_in(), "<w>", 0)
    w = get_domain("stack").make_world(problem, render=False)
    s = w.initial_state()
    obs = samplers.sampler_observation(w, s, "none", image=False)
    proposals = samplers.GeometricGoalSampler(seed=0).propose(obs, PICK, 8,
                                                              truth=Truth(s, facts.symbolic_state(w, s), problem))
    return w, s, proposals


def test_the_blocker_beside_the_block_is_named_and_the_far_one_is_not(scene):
    w, s, proposals = scene
    refiner = get_domain("stack").make_refiner(w, SearchStats(), 0)
    failures = [(p, refiner.refine(s, PICK, p)) for p in proposals]
    assert all(not r.ok and r.kind in obstruction.COLLISION_KINDS for _, r in failures)
    found = obstruction.obstructors(w, s, PICK, failures)
    assert found in (("bx",), ("by",))
    assert any(obstruction.approach_clear(w, obstruction.without(s, found), "a", p.pose) for p in proposals)
    assert not any(obstruction.approach_clear(w, obstruction.without(s, ["far0", "far1"]), "a", p.pose)
                   for p in proposals)


def test_a_block_in_the_open_has_no_obstructor():
    problem = parse_stack(boxed_in(gap=-0.15), "<w>", 0)
    w = get_domain("stack").make_world(problem, render=False)
    s = w.initial_state()
    obs = samplers.sampler_observation(w, s, "none", image=False)
    p = samplers.GeometricGoalSampler(seed=0).propose(obs, PICK, 1, truth=Truth(s, facts.symbolic_state(w, s), problem))[0]
    assert obstruction.approach_clear(w, s, "a", p.pose)
    assert obstruction.obstructors(w, s, PICK, [(p, Refinement(False, kind="goal_collision"))]) == ()


def test_an_obstruction_where_the_block_was_moved_is_no_fact_of_the_start(scene):
    w, s, proposals = scene
    failures = [(p, Refinement(False, kind="goal_collision")) for p in proposals]
    assert obstruction.learned_obstructors(w, s, s, PICK, failures) in (("bx",), ("by",))
    poses = dict(s.object_poses)
    poses["a"] = np.array(poses["a"])
    poses["a"][0, 3] += 0.001  # a nudged: the facts of the start say nothing of it here
    moved = replace(s, object_poses=poses, _cache={})
    assert obstruction.learned_obstructors(w, s, moved, PICK, failures) == ()
    assert obstruction.obstructors(w, moved, PICK, failures) != ()


def test_a_place_no_proposal_of_reaches_names_its_target_block_while_it_stands_where_it_started(scene):
    w, s, proposals = scene
    place = Action("place", "a", "bx")
    out_of_reach = [(p, Refinement(False, kind="ik")) for p in proposals]
    assert obstruction.obstructors(w, s, place, out_of_reach) == ("bx",)
    assert obstruction.learned_obstructors(w, s, s, place, out_of_reach) == ("bx",)
    mixed = out_of_reach[:-1] + [(proposals[-1], Refinement(False, kind="goal_collision"))]
    assert obstruction.obstructors(w, s, place, mixed) == ()  # one failed otherwise: reach is not all of it
    assert obstruction.obstructors(w, s, Action("place", "a", "table_py"), out_of_reach) == ()  # a surface
    poses = dict(s.object_poses)
    poses["bx"] = np.array(poses["bx"])
    poses["bx"][1, 3] += 0.001
    moved = replace(s, object_poses=poses, _cache={})
    assert obstruction.learned_obstructors(w, s, moved, place, out_of_reach) == ()


def test_a_tower_that_tops_out_of_reach_names_its_bottom_block():
    from tests.tamp.domains.stack.test_blocksworld import world

    problem = parse_stack(world([{"name": "base", "size": 0.045, "on": "table_nx", "position": [-0.6, 0.0]},
                                 {"name": "mid", "size": 0.045, "on": "base"},
                                 {"name": "b", "size": 0.045, "on": "table_py", "position": [0.0, 0.5]}],
                                {"on": [["b", "mid"]]}), "<w>", 0)
    w = get_domain("stack").make_world(problem, render=False)
    s = w.initial_state()
    place = Action("place", "b", "mid")
    failures = [(None, Refinement(False, kind="straight_line_ik")), (None, Refinement(False, kind="ik"))]
    assert obstruction.learned_obstructors(w, s, s, place, failures) == ("base",)
