"""Unseen-ness by content: a dataset's training worlds are rebuilt from its problem file and trial
seeds, and a world shares a layout when every object stands where it stands in one of them."""
from pathlib import Path

import numpy as np
import pytest

from tamp.datagen import generate, open_dataset
from tamp.datagen.layouts import SAME_LAYOUT_M, layout, shares_layout, training_layouts
from tamp.problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems/stack_obstacle.yaml"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds")
    generate(str(PROBLEM), out, 3, seed=4, workers=1, shard_size=3, progress=False)
    return open_dataset(out)


def test_training_worlds_are_rebuilt_and_their_own_layouts_are_found(dataset):
    names, train, seeds = training_layouts(dataset)
    assert train.shape == (3, len(names), 2) and set(names) >= {"red", "blue", "yellow", "green", "obstacle"}
    for seed in seeds:
        assert shares_layout(load_problem(PROBLEM, seed=int(seed)), names, train)


def test_a_world_moved_beyond_the_tolerance_does_not_share_the_layout(dataset):
    names, train, seeds = training_layouts(dataset)
    problem = load_problem(PROBLEM, seed=int(seeds[0]))
    assert np.allclose(layout(problem)["red"], train[0, names.index("red")])
    moved = train[:1].copy()  # that world alone, with red moved past the tolerance
    moved[0, names.index("red")] += [SAME_LAYOUT_M + 0.01, 0.0]
    assert not shares_layout(problem, names, moved)


def test_held_out_trials_are_left_out_of_the_training_layouts(dataset):
    all_seeds = training_layouts(dataset)[2]
    _, train, seeds = training_layouts(dataset, heldout=all_seeds[:1])
    assert len(train) == 2 and list(seeds) == list(all_seeds[1:])


def test_worlds_with_different_objects_never_share_a_layout(tmp_path):
    """stack_random: each world has its own colours; the layouts hold NaN for the objects a world lacks,
    and a world matches only a training world of the very same objects."""
    problem = ROOT / "problems/stack_random.yaml"
    generate(str(problem), tmp_path / "ds", 2, seed=3, workers=1, shard_size=2, progress=False)
    names, train, seeds = training_layouts(open_dataset(tmp_path / "ds"))
    worlds = [load_problem(problem, seed=int(s)) for s in seeds]
    assert set(names) == {n for w in worlds for n in layout(w)}
    assert np.isnan(train).any()  # two worlds of 3-5 of 8 colours: some colour is missing from one
    for w in worlds:
        assert shares_layout(w, names, train)
    first = worlds[0]
    assert not shares_layout(first, names, train[1:])  # the other world: other objects, or elsewhere
    fewer = train[:1].copy()
    fewer[0, names.index(first.block_names[0])] = np.nan  # the same world less one object
    assert not shares_layout(first, names, fewer)
