"""learned.views: what the per-object heads see of a frame's objects, through the domain's hooks."""
import numpy as np
import pytest

from learned.views import DEFAULT_SLOTS, column_feet, keep_some, object_views
from tamp.geometry import pose_matrix
from tamp.problem import load_problem
from tamp.registry import get_domain
from tamp.scene import project_to_image


def _pose(x, y, z, yaw=0.0):
    return pose_matrix((x, y, z), yaw)


def _frame():
    nan = np.full((4, 4), np.nan)
    return np.stack([
        _pose(-0.45, 0.00, 0.025, 0.3),    # seen
        _pose(-0.45, 0.00, 0.075, -0.2),   # on top of block 0: block 0 is covered, this one seen
        nan,                               # absent from this world
        _pose(-0.35, 0.15, 0.025, 1.0),    # seen
        _pose(3.00, 3.00, 0.025, 0.0),     # out of the image
    ])[None]


def test_object_views_give_pixels_yaws_and_centres_of_the_seen_objects_only():
    camera = load_problem("problems/stack_obstacle.yaml", seed=0).camera
    hooks = get_domain("stack").learned
    slots = hooks.object_slots
    px, yaw, valid, xyz = object_views(_frame(), camera, hooks)
    assert px.shape == (1, slots, 2) and yaw.shape == valid.shape == (1, slots)
    assert xyz.shape == (1, slots, 3) and xyz[0, 1] == pytest.approx([-0.45, 0.0, 0.075])
    assert valid[0].tolist() == [0, 1, 0, 1, 0] + [0] * (slots - 5)
    assert yaw[0, [1, 3]] == pytest.approx([-0.2, 1.0], abs=1e-6)
    uv = project_to_image(camera, np.array([[-0.35, 0.15, 0.025]]))[0] - 0.5
    assert px[0, 3] == pytest.approx(-1 + 2 * uv / (np.array([camera.width, camera.height]) - 1), abs=1e-5)


def test_without_domain_hooks_every_present_object_in_view_is_seen_and_stands_on_its_own():
    camera = load_problem("problems/stack_obstacle.yaml", seed=0).camera
    px, yaw, valid, xyz = object_views(_frame(), camera)
    assert valid.shape == (1, DEFAULT_SLOTS) and valid[0, :5].tolist() == [1, 1, 0, 1, 0]
    poses = _frame()[0]
    feet = column_feet(np.repeat(poses[None], 2, axis=0), np.array([1, -1]))
    assert feet == pytest.approx(poses[[1, 0], :3, 3])


def test_the_domain_gives_the_foot_of_a_column():
    nan = np.full((4, 4), np.nan)
    poses = np.stack([_pose(-0.45, 0.00, 0.025, 0.0), _pose(-0.45, 0.01, 0.075, 0.0), nan])
    feet = column_feet(np.repeat(poses[None], 2, axis=0), np.array([1, 0]), get_domain("stack").learned)
    assert feet == pytest.approx(np.repeat(poses[None, 0, :3, 3], 2, axis=0))


def test_keep_some_keeps_valid_objects_first_and_is_seeded():
    valid = np.array([[0, 1, 0, 1, 1, 1, 0], [0, 0, 0, 0, 0, 1, 0]], np.float32)
    yaw = np.tile(np.arange(7, dtype=np.float32), (2, 1))
    px = np.stack([yaw, -yaw], axis=-1)
    p, y, v, c = keep_some(px, yaw, valid, 3, 5, 10 * px)
    assert v.tolist() == [[1, 1, 1], [1, 0, 0]] and np.array_equal(c, 10 * p)
    assert set(y[0].tolist()) <= {1, 3, 4, 5} and y[1, 0] == 5 and np.array_equal(p[..., 0], y)
    assert all(np.array_equal(a, b) for a, b in zip((p, y, v), keep_some(px, yaw, valid, 3, seed=5)))
