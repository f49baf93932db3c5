"""tamp.plan_record: the plan JSON's trajectories name their joints, keep their velocities and say when each step
starts (absolute), and the JSON records its scene."""
import numpy as np
import pytest

from tamp.registry import domain_of
from tamp.plan_record import annotate
from tamp.problem import load_problem
from tamp.solver import result_json, solve


def test_trajectories_get_joint_names_velocities_and_absolute_start_times():
    problem = load_problem("stack_obstacle", seed=3)
    world = domain_of(problem).make_world(problem)
    result = solve(problem, "geometric", seed=3, world=world)
    doc = annotate(result_json(result), result.plan, world, problem)
    assert doc["scene"]["problem"] == "stack_obstacle" and doc["scene"]["hash"].startswith("sha256:")
    start = 0.0
    for item, step in zip(doc["plan"], result.plan.steps):
        traj = item["trajectory"]
        assert traj["joint_names"][0] == "shoulder_pan_joint" and len(traj["joint_names"]) == 6
        assert traj["t"][0] == 0.0 and traj["t_start"] == pytest.approx(start, abs=1e-4)  # "t" stays per step
        assert np.allclose(traj["qd"], step.trajectory.qd, atol=1e-6) and len(traj["qd"]) == len(traj["q"])
        start += step.trajectory.duration
    assert start == pytest.approx(result.plan.duration)

