"""The navigation domain in Drake's simulator: a good drive passes; a drive through an obstacle fails naming
it; a drive the base cannot follow, one that stops short and a broken plan fail with their reasons."""
from dataclasses import replace

import numpy as np
import pytest

from tamp.registry import get_domain
from tamp.domains.navigate.skills import time_base_path
from tamp.domains.navigate.task import Investigate, standoff_q
from tamp.domains.navigate.world import NavWorld
from tamp.motion import Trajectory
from tamp.plan import Plan, PlanStep
from tamp.problem import problem_from_dict
from tamp.solver import solve, verify_plan

from .conftest import nav_data

BOX = {"boxes": [{"size": [0.5, 0.5, 0.5], "position": [0.0, 0.0], "yaw": 0.3}]}  # on the straight line to the barrel


def drive(problem, *points, speed_up: float = 1.0) -> Plan:
    """A one-step plan driving straight through the (x, y, yaw) points, 5 cm apart, at the domain's timing."""
    pts = [np.array([x, y, yaw]) for x, y, yaw in points]
    dense = [pts[0]]
    for a, b in zip(pts, pts[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b[:2] - a[:2]) / 0.05)))
        dense += [a + (b - a) * k / n for k in range(1, n + 1)]
    w = np.array(dense)
    tr = time_base_path(w)
    if speed_up != 1.0:
        tr = Trajectory(tr.t / speed_up, tr.q, tr.qd * speed_up)
    action = Investigate(problem.goal.investigate)
    step = PlanStep(action, action.labels()[0], np.eye(4), 0.0, w, tr)
    return Plan((action,), (step,))


@pytest.fixture(scope="module")
def straight(nav_problem):
    """Start (-2, 0) facing east, straight on to the barrel's west standoff pose (0.805, 0)."""
    end = standoff_q(nav_problem, "barrel", np.pi)
    return drive(nav_problem, (-2.0, 0.0, 0.0), (end[0], end[1], end[2]))


def simulate(problem, plan):
    return get_domain("navigate").simulate(problem, plan, None)


def test_a_straight_drive_to_the_standoff_passes_in_physics(nav_problem, straight):
    r = simulate(nav_problem, straight)
    assert r.success and r.reason == "", r.reason
    assert r.sim_time_s >= straight.duration and len(r.frames) > 20
    assert set(r.final_poses) == set(nav_problem.object_names)
    end = r.frames[-1][1].q
    assert abs(end[0] - straight.steps[0].trajectory.q[-1][0]) < 0.01 and abs(end[1]) < 0.01


def test_a_solved_plan_passes_in_physics_and_the_record_says_so(nav_problem):
    r = solve(nav_problem, "geometric", seed=0, plan_time_limit_s=10, verify="physics")
    assert r.success, r.reason
    v = r.verification
    assert v["kind"] == "physics" and v["verdict"] == "verified" and v["sim_time_s"] > r.plan.duration
    assert v["kinematic"]["verdict"] == "verified" and "note" not in v


def test_a_drive_through_a_clutter_box_fails_naming_it_in_physics_and_kinematically(straight):
    boxed = problem_from_dict(nav_data(clutter=BOX), "<boxed>", 0)
    r = simulate(boxed, straight)
    assert not r.success and r.reason.startswith("base touched clutter_0 at t="), r.reason
    assert "during investigate(barrel):drive" in r.reason and r.max_contact_n > 10.0  # N, measured by the plant
    # when the plan brings the base's front (0.495 m ahead of its centre) to the turned box's west corner
    corner = -0.25 * (np.cos(0.3) + np.sin(0.3))
    tr = straight.steps[0].trajectory
    planned = float(np.interp(corner - 0.495, np.asarray(tr.q)[:, 0], tr.t))
    t = float(r.reason.split("t=")[1].split(" s")[0])
    assert abs(t - planned) < 0.03, (r.reason, planned)
    world = NavWorld(boxed, render=False)
    ok, reason, _, record = verify_plan(boxed, world, world.initial_state(), straight, "physics")
    assert not ok and "clutter_0" in reason and record["kinematic"]["verdict"] == "failed"
    assert "clutter_0" in record["kinematic"]["reason"]


def test_a_drive_through_an_object_names_the_object(nav_problem):
    through = drive(nav_problem, (-2.0, 0.0, 0.0), (2.0, 0.0, 0.0))  # on into the barrel
    r = simulate(nav_problem, through)
    assert not r.success and r.reason.startswith("base touched barrel at t="), r.reason


def test_a_drive_too_fast_to_follow_stopping_short_or_starting_elsewhere_fails(nav_problem, straight):
    end = straight.steps[0].trajectory.q[-1]
    fast = simulate(nav_problem, drive(nav_problem, (-2.0, 0.0, 0.0), (end[0], 0.0, 0.0), speed_up=30.0))
    assert not fast.success and "off its path" in fast.reason, fast.reason
    short = simulate(nav_problem, drive(nav_problem, (-2.0, 0.0, 0.0), (-0.5, 0.0, 0.0)))
    assert not short.success and "ends off a standoff pose of barrel" in short.reason, short.reason
    step = straight.steps[0]
    moved = replace(step, trajectory=Trajectory(step.trajectory.t, step.trajectory.q + [0.5, 0, 0],
                                                step.trajectory.qd))
    broken = simulate(nav_problem, Plan(straight.options, (moved,)))
    assert not broken.success and "a broken plan" in broken.reason, broken.reason


def test_the_time_limit_holds_in_physics(nav_problem, straight):
    slow = replace(nav_problem, episode_time_limit_s=1.0)
    r = simulate(slow, straight)
    assert not r.success and r.reason.startswith("time out"), r.reason
