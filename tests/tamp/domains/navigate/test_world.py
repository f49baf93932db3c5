"""The navigation world: collisions of the base, the overhead image, the standoff geometry."""
import math

import numpy as np
import pytest

from tamp.domains.navigate import sampler_observation
from tamp.domains.navigate.task import at_object, standoff_distance, standoff_error, standoff_q, symbolic_state
from tamp.scene import project_to_image


def q(x, y, yaw=0.0):
    return np.array([x, y, yaw])


def test_the_start_is_free_and_the_base_collides_with_objects_it_overlaps(nav_world):
    s = nav_world.initial_state()
    assert s.q.shape == (3,) and nav_world.collision_free(s.q)
    assert not nav_world.collision_free(q(2.0, 0.0))  # on the barrel
    assert not nav_world.collision_free(q(1.3, 0.0))  # front 0.095 m into the barrel (radius 0.3)
    assert nav_world.collision_free(q(1.2, 0.0))  # front 0.005 m short of it
    assert nav_world.colliders(q(2.0, 0.0)) == ["barrel"]


def test_a_box_collides_by_its_footprint_and_yaw_matters(nav_world):
    # the base's box is 0.99 x 0.67: beside the barrel sideways it fits where lengthwise it does not
    assert nav_world.collision_free(q(2.0, 0.75, 0.0))
    assert not nav_world.collision_free(q(2.0, 0.75, math.pi / 2))


def test_edges_are_checked_along_the_segment(nav_world):
    assert not nav_world.edge_collision_free(q(0.0, 0.0), q(3.5, 0.0))  # through the barrel
    assert nav_world.edge_collision_free(q(0.0, 0.0), q(1.0, 0.0))
    assert nav_world.edge_collision_free(q(0.0, 0.0, 3.1), q(0.0, 0.0, -3.1))  # the short way round


def test_the_overhead_image_is_64x64_rgb_and_shows_the_objects_where_the_camera_projects_them(nav_world, nav_problem):
    s = nav_world.initial_state()
    img = nav_world.render(s)
    assert img.shape == (64, 64, 3) and img.dtype == np.uint8
    for name, channel in (("barrel", 2), ("pylon", 0), ("block", 0)):
        u, v = project_to_image(nav_problem.camera, [[*nav_problem.object(name).position, 0.9]])[0]
        patch = img[int(v) - 1:int(v) + 2, int(u) - 1:int(u) + 2].reshape(-1, 3).astype(int)
        assert patch[:, channel].max() > 150, (name, patch)
    moved = nav_world.render(s.with_q(q(0.0, 2.0, 1.0)))
    assert np.abs(moved.astype(int) - img.astype(int)).sum() > 1000  # the robot moved in the image


def test_standoff_poses_face_the_object_at_the_standoff_distance(nav_problem):
    d = standoff_distance(nav_problem, "barrel")
    assert d == pytest.approx(0.3 + 0.495 + 0.4)
    for bearing in np.linspace(-3, 3, 7):
        g = standoff_q(nav_problem, "barrel", bearing)
        assert standoff_error(nav_problem, "barrel", g) == pytest.approx((0.0, 0.0), abs=1e-9)
        assert at_object(nav_problem, g) == "barrel"
    g = standoff_q(nav_problem, "barrel", 0.0)
    g[2] += 0.3  # looking away by 17 degrees
    assert at_object(nav_problem, g) is None
    assert at_object(nav_problem, standoff_q(nav_problem, "barrel", 0.0, radial=0.35)) is None


def test_the_symbolic_state_says_which_object_the_robot_is_at(nav_world, nav_problem):
    s = nav_world.initial_state()
    assert symbolic_state(nav_world, s).at is None
    at = s.with_q(standoff_q(nav_problem, "pylon", 2.0))
    assert symbolic_state(nav_world, at).at == "pylon"
    obs = sampler_observation(nav_world, at, image=False)
    assert obs.image is None and np.array_equal(obs.q, at.q)
    assert np.array_equal(obs.ee_pose, [at.q[0], at.q[1], 0.0, 0.0, 0.0, at.q[2]])  # the network's six numbers
    assert not hasattr(obs, "problem") and not hasattr(obs, "state")  # the scene reaches baselines as Truth only
