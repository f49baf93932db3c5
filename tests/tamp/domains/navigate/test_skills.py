"""The drive refiner: a certified drive is kept only if the plan through it can end within the episode's
time limit (the drives of a plan add up)."""
from tamp.registry import get_domain
from tamp.domains.navigate.task import Investigate
from tamp.plan import SearchStats
from tamp.problem import problem_from_dict
from tamp.protocol import Truth
from tamp.solver import solve

from .conftest import nav_data

NAV = get_domain("navigate")


def _drive(refiner, world, state, target: str):
    """Refine investigate(target) from `state` with the geometric sampler's first proposal."""
    problem = world.problem
    symbolic = NAV.symbolic_state(world, state)
    obs = NAV.sampler_observation(world, state, symbolic, image=False)
    action = Investigate(target)
    proposal = NAV.samplers["geometric"](0).propose(obs, action, 1, truth=Truth(state, symbolic, problem))[0]
    return refiner.refine(state, action, proposal)


def _two_drives(limit_s: float):
    """investigate(barrel), then investigate(block) from where the first drive ended."""
    world = NAV.make_world(problem_from_dict(nav_data(episode_time_limit_s=limit_s), "<nav fixture>", 0), render=False)
    refiner = NAV.make_refiner(world, SearchStats(), 0)
    first = _drive(refiner, world, world.initial_state(), "barrel")
    second = _drive(refiner, world, first.end_state, "block") if first.ok else None
    return first, second


def _duration(refinement) -> float:
    return NAV.timed(refinement.steps[0]).trajectory.duration


def test_a_drive_longer_than_the_episode_limit_is_refused_with_its_end_time():
    first, second = _two_drives(limit_s=100.0)
    assert first.ok and second.ok, (first.reason, second and second.reason)
    refused, _ = _two_drives(limit_s=0.5 * _duration(first))
    assert not refused.ok and "past the episode's" in refused.reason


def test_drives_add_up_against_the_episode_limit():
    first, second = _two_drives(limit_s=100.0)
    each = max(_duration(first), _duration(second))
    together = _duration(first) + _duration(second)
    a, b = _two_drives(limit_s=(each + together) / 2)  # room for either drive alone, not for both
    assert a.ok and not b.ok and "past the episode's" in b.reason


def test_a_search_whose_every_drive_is_too_long_finds_no_plan_instead_of_one_that_times_out():
    r = solve(problem_from_dict(nav_data(episode_time_limit_s=2), "<nav fixture, 2 s>", 0), "geometric",
              seed=0, plan_time_limit_s=10)
    assert not r.solved and "time out" not in r.reason
