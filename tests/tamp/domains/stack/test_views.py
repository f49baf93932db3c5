"""tamp.domains.stack.views: which stacked blocks a camera sees, and the foot of a block's column."""
from pathlib import Path

import numpy as np
import pytest

from tamp.domains.stack.views import column_foot, rest_heights, visible_objects
from tamp.geometry import pose_matrix
from tamp.problem import load_problem

ROOT = Path(__file__).resolve().parents[4]


def _pose(x, y, z, yaw=0.0):
    return pose_matrix((x, y, z), yaw)


def test_a_block_under_another_is_covered_and_an_absent_one_unseen():
    nan = np.full((4, 4), np.nan)
    poses = np.stack([_pose(-0.45, 0.0, 0.025, 0.3), _pose(-0.45, 0.0, 0.075, -0.2), nan,
                      _pose(-0.35, 0.15, 0.025, 1.0)])[None]
    centres, yaw, seen = visible_objects(poses)
    assert seen[0].tolist() == [False, True, False, True]
    assert centres[0, 2].tolist() == [0, 0, 0] and yaw[0, [1, 3]] == pytest.approx([-0.2, 1.0])


def test_the_foot_of_a_column_is_its_lowest_block_and_a_block_on_the_table_is_its_own():
    nan = np.full((4, 4), np.nan)
    poses = np.stack([
        _pose(-0.45, 0.00, 0.025),    # bottom of a three-block tower
        _pose(-0.45, 0.01, 0.075),    # middle (1 cm off: stacks are not exact)
        _pose(-0.44, 0.00, 0.125),    # top
        nan,
        _pose(-0.35, 0.15, 0.025),    # alone on the table
    ])
    feet = column_foot(np.repeat(poses[None], 5, axis=0), np.array([2, 1, 0, 4, -1]))
    assert feet[:3] == pytest.approx(np.repeat(poses[None, 0, :3, 3], 3, axis=0))
    assert feet[3] == pytest.approx(poses[4, :3, 3])
    assert feet[4] == pytest.approx(poses[0, :3, 3])  # no reference object: the first object's row, as elsewhere


def test_rest_heights_are_each_level_of_a_column_on_every_support():
    problem = load_problem(ROOT / "problems" / "tower3.yaml", seed=0)
    size, top = problem.blocks[0].dims[2], problem.table.top_z
    n = len(problem.blocks)
    assert rest_heights(problem) == pytest.approx([top + (i + 0.5) * size for i in range(n)])
    surfaces = load_problem(ROOT / "problems" / "blocksworld_example.yaml", seed=0)
    levels = rest_heights(surfaces)
    for s in surfaces.surfaces:  # a block on each surface, and on a block there
        for b in surfaces.blocks:
            assert np.min(np.abs(levels - (s.top_z + b.dims[2] / 2))) < 1e-9
            assert np.min(np.abs(levels - (s.top_z + 1.5 * b.dims[2]))) < 1e-9
