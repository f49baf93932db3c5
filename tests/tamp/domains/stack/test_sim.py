"""Execution in physics (tamp/domains/stack/sim.py): a good plan stacks in Drake's simulator; the
same plan fails, with the reason named, when its support block is moved 3 cm, when the gripper
opens early, and when an obstacle stands in the held block's way."""
from dataclasses import replace

import numpy as np
import pytest

from tamp.domains.stack import sim
from tamp.plan import Plan
from tamp.types import ObstacleSpec

@pytest.fixture(scope="module")
def solved(default_solve):
    """The default scene's verified geometric plan: pick(yellow), place(yellow, on=green)."""
    problem, r = default_solve
    return problem, r.plan, r.search.world


def _support(plan: Plan) -> tuple[str, str]:
    place = next(s.action for s in plan.steps if s.action.kind == "place")
    return place.block, place.target


def _moved(problem, name, d):
    blocks = tuple(replace(b, position=tuple(np.add(b.position, d))) if b.name == name else b for b in problem.blocks)
    return replace(problem, blocks=blocks)


def test_a_good_plan_stacks_in_physics(solved):
    problem, plan, _ = solved
    res = sim.simulate(problem, plan, record=False)
    assert res.success, res.reason
    top, bottom = _support(plan)
    P, Q = res.final_block_poses[top], res.final_block_poses[bottom]
    assert np.linalg.norm(P[:2, 3] - Q[:2, 3]) < 0.01
    assert abs(P[2, 3] - Q[2, 3] - 0.05) < 0.005  # resting on it (a compliant contact: ~1 mm)
    assert plan.duration <= res.sim_time_s <= plan.duration + sim.SETTLE_S + 1e-6
    assert set(res.final_block_poses) == set(problem.block_names)


def test_support_moved_3cm_under_the_plan_topples(solved):
    problem, plan, _ = solved
    top, bottom = _support(plan)
    res = sim.simulate(_moved(problem, bottom, (0.03, 0.0, 0.0)), plan, record=False)
    assert not res.success
    assert f"{top} toppled off {bottom}" in res.reason, res.reason


def test_gripper_opening_early_drops_the_block(solved):
    problem, plan, _ = solved
    top, _ = _support(plan)
    steps = list(plan.steps)
    lift = next(i for i, s in enumerate(steps) if s.label.endswith(":lift"))
    steps[lift] = replace(steps[lift], gripper=0.085)  # open while lifting
    res = sim.simulate(problem, replace(plan, steps=tuple(steps)), record=False)
    assert not res.success
    assert f"block {top} slipped from the gripper" in res.reason and "lift" in res.reason, res.reason


def test_held_block_driven_into_an_obstacle_names_the_contact(solved):
    problem, plan, _ = solved
    top, bottom = _support(plan)
    # the support block taken away and a 7 cm obstacle standing where it was: the plan, unchanged,
    # lowers the held block (its bottom to ~6 cm) into the obstacle, the fingertips (7.5 cm) just clear
    B = problem.block(bottom)
    plinth = ObstacleSpec("plinth", (B.size, B.size, 0.07), (B.position[0], B.position[1], 0.035), B.yaw)
    edited = replace(_moved(problem, bottom, (0.25, -0.25, 0.0)), obstacles=problem.obstacles + (plinth,))
    res = sim.simulate(edited, plan, record=False)
    assert not res.success
    assert f"{top} (held) touched the plinth" in res.reason and "add_to_stack" in res.reason, res.reason
