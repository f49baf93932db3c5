"""The learned prior covers only the options that can start in the observed state, for both shipped models."""
import pytest

from learned import LearnedGoalSampler
from learned.shipped import WEIGHTS_DIR
from tamp import load_problem
from tamp.planning import PlanningKit


@pytest.fixture(scope="module")
def kit():
    return PlanningKit(load_problem("stack_obstacle", seed=3), seed=3)


@pytest.mark.parametrize("weights", ["model.pt", "stack_prompted/model.pt"])
def test_the_prior_scores_only_picks_at_the_start_and_only_the_held_blocks_places_after_a_pick(kit, weights):
    sampler = LearnedGoalSampler.load(WEIGHTS_DIR / weights)
    sampler.check_problem(kit.problem)
    state = kit.initial_state()
    start = sampler.prior(kit.observe(state))
    assert set(start) == set(kit.legal_options(state))  # the picks of this world's blocks, nothing else
    assert sum(start.values()) == pytest.approx(1.0)
    held = sampler.prior(kit.observe(state, prev_label="pick(red):lift"))
    assert held and all(a.kind == "place" and a.block == "red" for a in held)
    assert {a.target for a in held} == {b.name for b in kit.problem.blocks} - {"red"}
    assert sum(held.values()) == pytest.approx(1.0)
