"""OMPL Reeds-Shepp planning of the base with Drake collision checks."""
import math

import numpy as np
import pytest

from tamp import motion
from tamp.domains.navigate.motion import plan_base_path
from tamp.domains.navigate.world import NavWorld
from tamp.problem import problem_from_dict

from .conftest import nav_data


def q(x, y, yaw=0.0):
    return np.array([x, y, yaw])


@pytest.fixture(scope="module")
def walled():
    """The fixture yard with a 3 m wall of clutter across the straight line to the barrel."""
    data = nav_data()
    data["objects"]["barrel"]["position"] = [2.5, 0.0]
    problem = problem_from_dict(data, "<walled>", 0)
    from dataclasses import replace
    from tamp.types import ObstacleSpec
    wall = ObstacleSpec("wall", (0.3, 3.0, 0.6), (0.0, 0.0, 0.3), 0.0)
    return NavWorld(replace(problem, clutter=(wall,)), render=False)


def test_a_path_around_a_wall_is_found_certified_and_avoids_the_clutter(walled):
    motion.seed_planning(0)
    start, goal = q(-2.0, 0.0), q(1.3, 0.0)
    w = plan_base_path(walled, start, goal, max_checks=40000)
    assert np.allclose(w[0], start) and np.allclose(w[-1], goal)
    assert np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1).max() < 0.08  # dense
    assert all(walled.collision_free(p) for p in w)
    assert all(walled.edge_collision_free(a, b) for a, b in zip(w[:-1], w[1:]))
    assert np.abs(w[:, 1]).max() > 1.5  # it went round the wall's end (|y| > 1.5 m)
    assert all(walled.in_bounds(p) for p in w)


def test_same_seed_same_path(walled):
    paths = []
    for _ in range(2):
        motion.seed_planning(7)
        paths.append(plan_base_path(walled, q(-2.0, 0.0), q(1.3, 0.0, 0.2), max_checks=40000))
    assert paths[0].shape == paths[1].shape and np.allclose(paths[0], paths[1])


def test_goals_in_collision_or_outside_the_yard_are_typed_errors(walled):
    with pytest.raises(motion.GoalInCollision, match="wall"):
        plan_base_path(walled, q(-2.0, 0.0), q(0.0, 0.5))
    with pytest.raises(motion.GoalInCollision, match="outside the yard"):
        plan_base_path(walled, q(-2.0, 0.0), q(4.5, 0.0))
    with pytest.raises(motion.StartInCollision):
        plan_base_path(walled, q(0.0, 0.0), q(-2.0, 0.0))


def test_paths_near_the_yard_edge_stay_inside_it(walled):
    # a turn-around at the yard's edge: the Reeds-Shepp curve between two in-bound poses may bulge outside
    (lx, ly), (hx, hy) = walled.bounds
    for seed in range(3):
        motion.seed_planning(seed)
        w = plan_base_path(walled, q(-2.0, hy - 0.4, 0.0), q(-2.5, hy - 0.4, math.pi), max_checks=40000)
        assert all(walled.in_bounds(p) for p in w)
