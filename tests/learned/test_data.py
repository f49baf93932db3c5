"""learned.data: what the yaw head's all-blocks term sees of a frame's blocks."""
import numpy as np
import pytest

from learned.data import MAX_BLOCKS, block_views
from tamp.problem import load_problem
from tamp.scene import project_to_image


def _pose(x, y, z, yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    X = np.eye(4)
    X[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    X[:3, 3] = x, y, z
    return X


def test_block_views_give_pixels_yaws_and_centres_of_the_seen_blocks_only():
    camera = load_problem("problems/stack_obstacle.yaml", seed=0).camera
    nan = np.full((4, 4), np.nan)
    poses = np.stack([
        _pose(-0.45, 0.00, 0.025, 0.3),    # seen
        _pose(-0.45, 0.00, 0.075, -0.2),   # on top of block 0: block 0 is covered, this one seen
        nan,                               # absent from this world
        _pose(-0.35, 0.15, 0.025, 1.0),    # seen
        _pose(3.00, 3.00, 0.025, 0.0),     # out of the image
    ])[None]
    px, yaw, valid, xyz = block_views(poses, camera)
    assert px.shape == (1, MAX_BLOCKS, 2) and yaw.shape == valid.shape == (1, MAX_BLOCKS)
    assert xyz.shape == (1, MAX_BLOCKS, 3) and xyz[0, 1] == pytest.approx([-0.45, 0.0, 0.075])
    assert valid[0].tolist() == [0, 1, 0, 1, 0] + [0] * (MAX_BLOCKS - 5)
    assert yaw[0, [1, 3]] == pytest.approx([-0.2, 1.0], abs=1e-6)
    uv = project_to_image(camera, np.array([[-0.35, 0.15, 0.025]]))[0] - 0.5
    assert px[0, 3] == pytest.approx(-1 + 2 * uv / (np.array([camera.width, camera.height]) - 1), abs=1e-5)


def test_the_foot_of_a_column_is_its_lowest_block_and_a_block_on_the_table_is_its_own():
    from learned.data import column_feet

    nan = np.full((4, 4), np.nan)
    poses = np.stack([
        _pose(-0.45, 0.00, 0.025, 0.0),    # bottom of a three-block tower
        _pose(-0.45, 0.01, 0.075, 0.0),    # middle (1 cm off: stacks are not exact)
        _pose(-0.44, 0.00, 0.125, 0.0),    # top
        nan,
        _pose(-0.35, 0.15, 0.025, 0.0),    # alone on the table
    ])
    feet = column_feet(np.repeat(poses[None], 5, axis=0), np.array([2, 1, 0, 4, -1]))
    assert feet[:3] == pytest.approx(np.repeat(poses[None, 0, :3, 3], 3, axis=0))
    assert feet[3] == pytest.approx(poses[4, :3, 3])
    assert feet[4] == pytest.approx(poses[0, :3, 3])  # no reference object: the first object's row, as elsewhere


def test_keep_some_keeps_valid_blocks_first_and_is_seeded():
    from learned.data import keep_some

    valid = np.array([[0, 1, 0, 1, 1, 1, 0], [0, 0, 0, 0, 0, 1, 0]], np.float32)
    yaw = np.tile(np.arange(7, dtype=np.float32), (2, 1))
    px = np.stack([yaw, -yaw], axis=-1)
    p, y, v, c = keep_some(px, yaw, valid, 3, 5, 10 * px)
    assert v.tolist() == [[1, 1, 1], [1, 0, 0]] and np.array_equal(c, 10 * p)
    assert set(y[0].tolist()) <= {1, 3, 4, 5} and y[1, 0] == 5 and np.array_equal(p[..., 0], y)
    assert all(np.array_equal(a, b) for a, b in zip((p, y, v), keep_some(px, yaw, valid, 3, seed=5)))


def test_interleave_spreads_each_dataset_evenly_and_keeps_its_order():
    from pathlib import Path

    from learned.data import interleave

    shards = [Path(f"a/{i}") for i in range(6)] + [Path(f"b/{i}") for i in range(3)]
    out = interleave(shards, lambda s: s.parts[0])
    assert sorted(out) == sorted(shards)
    assert [s for s in out if s.parts[0] == "a"] == shards[:6]           # each dataset's own (shuffled) order kept
    assert all({s.parts[0] for s in out[i:i + 3]} == {"a", "b"} for i in range(0, 9, 3))  # every 3 hold both
    assert interleave(shards[:6], lambda s: s.parts[0]) == shards[:6]   # one dataset: unchanged
