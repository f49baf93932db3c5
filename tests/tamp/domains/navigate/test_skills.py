"""The drive refiner: a certified drive is kept only if it can end within the episode's time limit."""
from tamp.domains import get_domain
from tamp.domains.navigate.task import Investigate
from tamp.plan import SearchStats
from tamp.problem import problem_from_dict
from tamp.protocol import GoalProposal, Truth
from tamp.solve import solve

from .conftest import nav_data


def _refine_first_standoff(problem):
    domain = get_domain("navigate")
    world = domain.make_world(problem, render=False)
    state = world.initial_state()
    symbolic = domain.symbolic_state(world, state)
    sampler = domain.samplers["geometric"](0)
    action = Investigate("barrel")
    obs = domain.sampler_observation(world, state, symbolic, image=False)
    proposal: GoalProposal = sampler.propose(obs, action, 1, truth=Truth(state, symbolic, problem))[0]
    return domain.make_refiner(world, SearchStats(), 0).refine(state, action, proposal)


def test_a_drive_longer_than_the_episode_limit_is_refused_with_its_duration():
    fits = _refine_first_standoff(problem_from_dict(nav_data(), "<nav fixture>", 0))
    assert fits.ok, fits.reason
    short = problem_from_dict(nav_data(episode_time_limit_s=2), "<nav fixture, 2 s>", 0)
    refused = _refine_first_standoff(short)
    assert not refused.ok and "over the episode's 2 s" in refused.reason


def test_a_search_whose_every_drive_is_too_long_finds_no_plan_instead_of_one_that_times_out():
    r = solve(problem_from_dict(nav_data(episode_time_limit_s=2), "<nav fixture, 2 s>", 0), "geometric",
              seed=0, plan_time_limit_s=10)
    assert not r.solved and "time out" not in r.reason
