"""Tests of problems/stack_random.yaml and the schema keys it uses: continuous block areas with a
minimum spacing, palette colours with held-out ones (splits), obstacle distributions, drawn goals."""
from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import fcl
import numpy as np
import pytest
import yaml

from tamp.domains.stack.footprints import footprint, footprint_gap
from tamp.domains.stack.types import BlockSpec, ObstacleSpec
from tamp.problem import ProblemError, load_problem, problem_from_dict
from tamp.schema import PALETTE
from tamp.yaml_read import read_yaml

ROOT = Path(__file__).resolve().parents[4]
RANDOM = ROOT / "problems" / "stack_random.yaml"
DATA = read_yaml(RANDOM)
BLOCKS = DATA["blocks"]
TRAIN, HELD_OUT = set(BLOCKS["colors"]), set(BLOCKS["held_out_colors"])
SEEDS = range(150)


def worlds(split: str | None) -> list[Any]:
    return [load_problem(RANDOM, seed=s, split=split) for s in SEEDS]


@pytest.fixture(scope="module")
def train_worlds():
    return worlds(None)


@pytest.fixture(scope="module")
def test_worlds():
    return worlds("test")


def fcl_box(spec: BlockSpec | ObstacleSpec) -> fcl.CollisionObject:
    """The object's box, flattened to one height, for python-fcl (an independent check of the planar gaps)."""
    sx, sy = (spec.size, spec.size) if isinstance(spec, BlockSpec) else spec.size[:2]
    c, s = math.cos(spec.yaw), math.sin(spec.yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return fcl.CollisionObject(fcl.Box(sx, sy, 0.01), fcl.Transform(R, np.array([*spec.position[:2], 0.0])))


def gap(a: BlockSpec | ObstacleSpec, b: BlockSpec | ObstacleSpec) -> float:
    """fcl's distance between the two footprints (it reports overlapping boxes as -1: gap 0)."""
    return max(0.0, fcl.distance(fcl_box(a), fcl_box(b), fcl.DistanceRequest(), fcl.DistanceResult()))


def test_the_file_parses_and_is_the_same_world_for_the_same_seed_and_split():
    for split in (None, "train", "test"):
        a, b = load_problem(RANDOM, seed=7, split=split), load_problem(RANDOM, seed=7, split=split)
        assert a == b
    assert load_problem(RANDOM, seed=7) == load_problem(RANDOM, seed=7, split="train")
    layouts = {tuple(b.position for b in load_problem(RANDOM, seed=s).blocks) for s in range(20)}
    assert len(layouts) == 20  # continuous positions: every seed a different layout


def test_every_world_respects_count_area_reach_spacing_and_yaw(train_worlds, test_worlds):
    area, lo, hi = BLOCKS["area"], *BLOCKS["count"]
    yaws = []
    for p in train_worlds + test_worlds:
        assert lo <= len(p.blocks) <= hi
        for b in p.blocks:
            x, y = b.position[:2]
            assert area["x"][0] <= x <= area["x"][1] and area["y"][0] <= y <= area["y"][1]
            assert area["reach"][0] <= math.hypot(x, y) <= area["reach"][1]
            assert b.position[2] == pytest.approx(b.size / 2)
            yaws.append(b.yaw)
        for i, a in enumerate(p.blocks):
            for b in p.blocks[:i]:
                assert math.dist(a.position[:2], b.position[:2]) >= BLOCKS["min_spacing"]
    assert min(yaws) < -2.5 and max(yaws) > 2.5  # any yaw, not the paper's +-0.1 rad
    counts = {len(p.blocks) for p in train_worlds}
    assert counts == set(range(lo, hi + 1))


def test_obstacles_vary_in_number_and_size_and_keep_their_clearance(train_worlds, test_worlds):
    spec = DATA["obstacles"]
    numbers, sizes = set(), []
    for p in train_worlds + test_worlds:
        numbers.add(len(p.obstacles))
        for i, o in enumerate(p.obstacles):
            sizes.append(o.size)
            assert all(a <= s <= b for a, s, b in zip(spec["size_min"], o.size, spec["size_max"]))
            assert o.position[2] == pytest.approx(o.size[2] / 2)  # resting on the table
            for other in list(p.blocks) + list(p.obstacles[:i]):
                assert gap(o, other) >= spec["clearance"] - 1e-9
    assert numbers == {0, 1, 2}
    assert np.ptp(np.array(sizes), axis=0).min() > 0.03  # varied in every dimension


def test_training_worlds_never_draw_a_held_out_colour_and_held_out_worlds_always_do(train_worlds, test_worlds):
    for p in train_worlds:
        assert set(p.block_names) <= TRAIN
    for p in test_worlds:
        assert set(p.block_names) & HELD_OUT and set(p.block_names) <= TRAIN | HELD_OUT
    for p in train_worlds + test_worlds:
        assert all(b.color == PALETTE[b.name] for b in p.blocks)  # the renderer's colour: the palette's RGB
        assert p.possible_blocks == tuple(BLOCKS["colors"] + BLOCKS["held_out_colors"])  # one vocabulary
    seen = {n for p in train_worlds for n in p.block_names}
    assert seen == TRAIN


def test_the_goal_is_drawn_among_any_stack_a_pair_and_a_three_block_tower(train_worlds):
    kinds = set()
    for p in train_worlds:
        g = p.goal
        if g.any_stack is not None:
            assert g.any_stack == 2 and not g.on
            kinds.add("any_stack")
        elif len(g.on) == 1:
            kinds.add("on")
        else:
            (t1, b1), (t2, b2) = g.on
            assert t1 == b2 and len({t1, b1, t2}) == 3  # red on blue, green on red: one tower of three
            kinds.add("tower")
        assert all(top in p.block_names and bottom in p.block_names for top, bottom in g.on)
    assert kinds == {"any_stack", "on", "tower"}


def test_the_fixed_files_still_parse_as_fixed_worlds():
    for name in ("stack_obstacle", "tower3", "explicit_scene"):
        p = load_problem(name, seed=3)
        assert p.block_pool == () and p.possible_blocks == p.block_names
        assert load_problem(name, seed=3, split="test") == p  # nothing held out: the same world


def random_data() -> dict[str, Any]:
    return copy.deepcopy(DATA)


def set_in(data: dict, dotted: str, value: Any) -> dict:
    keys = dotted.split(".")
    node = data
    for k in keys[:-1]:
        node = node[k]
    if value is None:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return data


BAD = [
    ("count below one", "blocks.count", [0, 5], "blocks.count[0]", "expected a whole number >= 1, got 0"),
    ("count above the training colours", "blocks.count", [3, 9], "blocks.count[1]", "<= 8, got 9"),
    ("count upside down", "blocks.count", [5, 3], "blocks.count", "lower bound 5 is above upper bound 3"),
    ("spacing below the diagonal", "blocks.min_spacing", 0.05, "blocks.min_spacing", "below the block's diagonal"),
    ("area off the table", "blocks.area.x", [-1.2, -0.3], "blocks.area.x", "reaches off the table"),
    ("reach beyond the arm", "blocks.area.reach", [0.3, 0.95], "blocks.area.reach", "is not within 0.25..0.8 m"),
    ("area out of reach", "blocks.area.reach", [0.7, 0.8], "blocks.area", "lies wholly outside the reach"),
    ("held-out colour that is a training one", "blocks.held_out_colors", ["cyan", "red"],
     "blocks.held_out_colors[1]", "colour 'red' is also a training colour"),
    ("unknown held-out colour", "blocks.held_out_colors", ["teal"], "blocks.held_out_colors[0]", "unknown colour 'teal'"),
    ("spots and area", "blocks.spots", [[-0.4, 0.1]], "blocks", "either 'spots'"),
    ("jitter with an area", "blocks.jitter_xy", 0.01, "blocks.jitter_xy", "unknown key 'jitter_xy'"),
    ("obstacle size upside down", "obstacles.size_min", [0.2, 0.04, 0.06], "obstacles.size_max[0]", "below size_min"),
    ("obstacle count missing", "obstacles.count", None, "obstacles", "a mapping with 'count'"),
    ("negative clearance", "obstacles.clearance", -0.01, "obstacles.clearance", "expected a number >= 0"),
    ("nested one_of", "goal.one_of", [{"one_of": [{"any_stack": 2}]}], "goal.one_of[0].one_of", "unknown key 'one_of'"),
    ("a tower taller than the world", "goal.one_of", [{"random_tower": 6}], "goal.one_of[0].random_tower",
     "needs 6 blocks but the world has"),
    ("a bad alternative the seed did not draw", "goal.one_of", [{"any_stack": 2}, {"random_on": 0}, {"any_stack": 2}],
     "goal.one_of[1].random_on", "expected a whole number >= 1"),
]


@pytest.mark.parametrize("name,dotted,value,field,message", BAD, ids=[b[0] for b in BAD])
def test_bad_values_are_one_line_errors_naming_file_and_field(tmp_path, name, dotted, value, field, message):
    path = tmp_path / "r.yaml"
    path.write_text(yaml.safe_dump(set_in(random_data(), dotted, value), sort_keys=False))
    with pytest.raises(ProblemError) as info:
        load_problem(path, seed=0)
    err = info.value
    assert "\n" not in str(err) and str(err).startswith(f"{path}: ")
    assert err.field == field and message in err.message, str(err)


def test_an_area_too_small_for_the_blocks_names_the_seed():
    data = set_in(random_data(), "blocks.area", {"x": [-0.45, -0.40], "y": [-0.05, 0.05]})
    with pytest.raises(ProblemError, match=r"blocks\.area: could not place block .* sampled with seed 4$"):
        problem_from_dict(data, "tiny.yaml", seed=4)


def test_an_unknown_split_is_a_one_line_error():
    with pytest.raises(ProblemError, match=r"stack_random\.yaml: split: unknown split 'val' \(choose from train, test\)"):
        load_problem(RANDOM, seed=0, split="val")


def test_footprint_gap_matches_known_distances_and_fcl():
    a = footprint(BlockSpec("a", (1, 0, 0, 1), 0.05, (0.0, 0.0, 0.025)))
    b = footprint(BlockSpec("b", (1, 0, 0, 1), 0.05, (0.10, 0.0, 0.025)))
    assert footprint_gap(a, b) == pytest.approx(0.05)
    turned = footprint(BlockSpec("c", (1, 0, 0, 1), 0.05, (0.10, 0.0, 0.025), math.pi / 4))
    assert footprint_gap(a, turned) == pytest.approx(0.10 - 0.025 - 0.025 * math.sqrt(2))
    assert footprint_gap(a, footprint(BlockSpec("d", (1, 0, 0, 1), 0.05, (0.02, 0.01, 0.025)))) == 0.0
    rng = np.random.default_rng(0)
    for _ in range(50):
        u, v = (ObstacleSpec("o", tuple(rng.uniform(0.02, 0.1, 3)), (*rng.uniform(-0.2, 0.2, 2), 0.05),
                             float(rng.uniform(-3, 3))) for _ in range(2))
        assert footprint_gap(footprint(u), footprint(v)) == pytest.approx(gap(u, v), abs=1e-9)


def test_the_geometric_sampler_solves_a_seeded_world_verified_in_physics():
    from tamp.solver import solve

    problem = load_problem(RANDOM, seed=1)  # 4 blocks at any yaw, an obstacle; goal: any two stacked
    assert len(problem.blocks) == 4 and problem.obstacles and problem.goal.any_stack == 2
    result = solve(problem, "geometric", seed=1, verify="physics")
    assert result.success, result.reason
    assert result.verification["kind"] == "physics" and result.verification["verdict"] == "verified"
    final = {n: np.array(v["xyz"]) for n, v in result.verification["final_block_poses"].items()}
    stacked = [(a, b) for a in final for b in final
               if a != b and np.linalg.norm(final[a][:2] - final[b][:2]) < 0.02
               and abs(final[a][2] - final[b][2] - 0.05) < 0.005]
    assert len(stacked) == 1  # the simulated blocks really stand one on another
