"""The place's guarded descent (tamp/domains/stack/refine.py): a release proposed a little high or low ends
GUARDED_DROP above the support, as the geometric place does; one out of the guard's reach is judged as is."""
from dataclasses import replace

import numpy as np
import pytest

from tamp.domains.stack import facts, refine, samplers
from tamp.domains.stack.options import Action
from tamp.plan import SearchStats
from tamp.problem import load_problem
from tamp.protocol import Truth
from tamp.registry import get_domain
from tests.tamp.domains.stack.conftest import ROOT


@pytest.fixture(scope="module")
def holding():
    """The default scene with yellow picked (the geometric pick), and the geometric release onto green."""
    problem = load_problem(ROOT / "problems/stack_obstacle.yaml", seed=0)
    domain = get_domain("stack")
    w = domain.make_world(problem, render=False)
    s = w.initial_state()
    sampler = samplers.GeometricGoalSampler(seed=0)

    def propose(state, action):
        obs = samplers.sampler_observation(w, state, "none", image=False)
        truth = Truth(state, facts.symbolic_state(w, state), problem)
        return sampler.propose(obs, action, 1, truth=truth)[0]

    refiner = domain.make_refiner(w, SearchStats(), 0)
    picked = refiner.refine(s, Action("pick", "yellow"), propose(s, Action("pick", "yellow")))
    assert picked.ok, picked.reason
    place = Action("place", "yellow", "green")
    return w, refiner, picked.end_state, place, propose(picked.end_state, place)


def release_goal(refinement):
    return next(st.goal for st in refinement.steps if st.label.endswith("open_gripper"))


@pytest.mark.parametrize("dz", [0.025, -0.012])
def test_a_release_a_little_high_or_low_descends_to_the_guarded_drop(holding, dz):
    w, refiner, s, place, p = holding
    straight = refiner.refine(s, place, p)
    shifted = refiner.refine(s, place, replace(p, pose=refine.raised(p.pose, dz)))
    assert straight.ok and shifted.ok, (straight.reason, shifted.reason)
    assert np.allclose(release_goal(shifted), release_goal(straight), atol=1e-9)
    G = shifted.end_state.object_poses
    assert G["yellow"][2, 3] == pytest.approx(G["green"][2, 3] + 0.05, abs=1e-6)  # resting on green's top
    B = release_goal(straight) @ s.grasp
    assert B[2, 3] - 0.025 - (G["green"][2, 3] + 0.025) == pytest.approx(refine.GUARDED_DROP, abs=1e-6)


def test_a_release_out_of_the_guards_reach_is_judged_as_proposed(holding):
    w, refiner, s, place, p = holding
    high = refiner.refine(s, place, replace(p, pose=refine.raised(p.pose, refine.GUARD_ABOVE + 0.01)))
    assert not high.ok and high.kind == "release_drop", high.reason


def test_a_transfer_runs_at_the_transfer_speed_and_the_rest_at_the_arms(default_solve):
    """A place's transfer (a held block through free space) is timed at TRANSFER_SPEED of the joint speed and
    acceleration limits, so the block does not pivot in the grasp; the arm's other motions keep the full limits."""
    from tamp.arm import ur5
    from tamp.domains.stack.execute import is_transfer

    _, r = default_solve
    moving = [s for s in r.plan.steps if len(s.waypoints) > 1]
    transfers = [s for s in moving if is_transfer(s)]
    assert transfers and len(transfers) < len(moving)
    speed, acceleration = refine.TRANSFER_SPEED * ur5.MAX_JOINT_SPEED, refine.TRANSFER_SPEED ** 2 * ur5.MAX_ACCELERATION

    def peak_acceleration(step):
        return np.abs(np.diff(step.trajectory.qd, axis=0) / np.diff(step.trajectory.t)[:, None]).max()

    for s in transfers:
        assert np.abs(s.trajectory.qd).max() <= speed * 1.02 and peak_acceleration(s) <= acceleration * 1.1
    assert max(peak_acceleration(s) for s in moving if not is_transfer(s)) > 1.5 * acceleration


def test_a_last_rise_that_ends_low_over_the_blocks_retreats_toward_the_base(holding):
    """Near the edge of reach a place's last rise may fall back to 4 or 2.5 cm, which leaves the open gripper over
    the tower (the end check refuses such a plan): the rise then moves back toward the base until it is clear."""
    from tamp.domains.stack.execute import clear_of_blocks

    w, refiner, s, place, p = holding
    placed = refiner.refine(s, place, p)
    assert placed.ok, placed.reason
    end = placed.end_state
    G = release_goal(placed)
    low = refine.raised(G, refine.PLACE_DONE_FALLBACKS[-1])  # the lowest fallback: 2.5 cm above the release
    path = refiner._line(end.with_q(placed.steps[-2].waypoints[-1]), low)
    assert not clear_of_blocks(w.fk(path[-1]), end.object_poses, w.problem)
    X, wp = refiner._retreat(end, low, path)
    assert clear_of_blocks(X, end.object_poses, w.problem) and np.allclose(w.fk(wp[-1]), X, atol=1e-4)
    assert X[2, 3] == pytest.approx(low[2, 3]) and np.allclose(wp[: len(path)], path)
    back = np.linalg.norm(low[:2, 3] - w.X_world_base[:2, 3]) - np.linalg.norm(X[:2, 3] - w.X_world_base[:2, 3])
    assert any(back == pytest.approx(r, abs=1e-6) for r in refine.RETREATS)
    high = refine.raised(G, refine.PLACE_DONE_UP)  # the full rise is clear: no retreat
    X_high, wp_high = refiner._retreat(end, high, path)
    assert X_high is high and wp_high is path


def test_a_transfer_is_planned_with_the_full_held_block_and_its_gap(holding, monkeypatch):
    """The place's free motion carries the block: the motion planner sees it at full size plus the transfer's gap
    (execute.HELD_OBSTACLE_GAP), not the checker's smaller box, and the box is the smaller one again after."""
    from tamp.domains.stack.execute import HELD_OBSTACLE_GAP
    from tamp.domains.stack.world import HELD_MARGIN
    w, refiner, s, place, p = holding
    seen = []
    plan = refiner.planner.plan

    def spy(start_q, goal, state, *args, **kwargs):
        seen.append((state.held, w.held_padding))
        return plan(start_q, goal, state, *args, **kwargs)
    monkeypatch.setattr(refiner.planner, "plan", spy)
    assert refiner.refine(s, place, p).ok
    assert seen == [("yellow", HELD_OBSTACLE_GAP)] and w.held_padding == -HELD_MARGIN
