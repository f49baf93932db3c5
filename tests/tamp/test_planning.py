"""PlanningKit: the public planner-building API reaches the task model, the sampler's view, collision checks
with a held block and the option refiner, without a domain's internals."""
import numpy as np

from tamp import load_problem
from tamp.planning import PlanningKit
from tamp.protocol import propose
from tamp.solver import make_sampler


def test_a_pick_refined_through_the_kit_holds_the_block_and_the_held_block_collides():
    kit = PlanningKit(load_problem("stack_obstacle", seed=3), seed=3)
    state = kit.initial_state()
    options = kit.legal_options(state)
    assert {str(o) for o in options} == {f"pick({b.name})" for b in kit.problem.blocks}  # nothing held yet
    obs = kit.observe(state)
    assert obs.image.shape == (64, 64, 3) and obs.q.shape == (6,)
    pick = kit.option("pick(red)")
    sampler = make_sampler("geometric", 3)
    proposal = propose(sampler, obs, pick, 4, lambda: kit.truth(state))[0]
    ref = kit.refine(state, pick, proposal)
    assert ref.ok, ref.reason
    held = ref.end_state
    assert held.held == "red" and not kit.goal_reached(held)
    assert all(o.kind == "place" and o.block == "red" for o in kit.legal_options(held))
    # lower the arm until the held block would be inside the table: a collision the arm alone does not have
    q = np.array(held.q)
    X = kit.world.fk(q)
    X[2, 3] = 0.02
    q_low = min(kit.world.ik(X, q_near=q), key=lambda c: np.abs(c - q).max())
    assert not kit.collision_free(q_low, held)
    assert kit.collision_free(held.q, held)


def test_a_refinement_that_fails_says_which_rule():
    kit = PlanningKit(load_problem("stack_obstacle", seed=3), seed=3)
    state = kit.initial_state()
    pick = kit.option("pick(red)")
    proposal = propose(make_sampler("geometric", 3), kit.observe(state, image=False), pick, 1,
                       lambda: kit.truth(state))[0]
    off = proposal.pose.copy()
    off[1, 3] += 0.04  # 4 cm beside the block: the fingers miss it
    ref = kit.refine(state, pick, type(proposal)(off, proposal.gripper, proposal.score))
    assert not ref.ok and ref.kind in ("grasp_offset", "straight_line_collision"), (ref.kind, ref.reason)
