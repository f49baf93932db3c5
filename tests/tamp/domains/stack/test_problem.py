"""Tests of tamp.problem: loading, sampling and strict validation of problem files."""
from __future__ import annotations

import copy
import math
import pickle
from pathlib import Path
from typing import Any, Callable

import pytest
import yaml

from tamp.domains.stack.footprints import footprint, footprints_overlap
from tamp.problem import ProblemError, load_problem, problem_from_dict
from tamp.resources import MODELS
from tamp.yaml_read import read_yaml
from tamp.domains.stack.types import BlockSpec, GoalSpec, ObstacleSpec, Problem

ROOT = Path(__file__).resolve().parents[4]
STACK = ROOT / "problems" / "stack_obstacle.yaml"
EXPLICIT = ROOT / "problems" / "explicit_scene.yaml"
TOWER3 = ROOT / "problems" / "tower3.yaml"

GRID = [(x, y) for x in (-0.54, -0.46, -0.38) for y in (-0.2, -0.1, 0.1, 0.2)]
OBSTACLE_SPOTS = [(-0.62, 0.0), (-0.54, 0.0), (-0.46, 0.0), (-0.38, 0.0), (-0.30, 0.0), (-0.46, 0.30), (-0.46, -0.30)]
START_Q = [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]
FOUR_SPOTS = [[-0.46, 0.15], [-0.46, -0.15], [-0.36, 0.15], [-0.36, -0.15]]
EPS = 1e-12


def explicit() -> dict[str, Any]:
    """A valid explicit problem, as parsed YAML."""
    return {
        "name": "t",
        "robot": {"start_q": list(START_Q)},
        "blocks": [
            {"name": "red", "position": [-0.46, 0.15]},
            {"name": "blue", "color": [0.1, 0.2, 0.9], "position": [-0.46, -0.15], "yaw": 0.2},
            {"name": "green", "position": [-0.36, 0.15]},
        ],
        "obstacles": [{"name": "box", "size": [0.08, 0.08, 0.1], "position": [-0.46, 0.0]}],
        "goal": {"on": ["red", "blue"]},
    }


def sampled() -> dict[str, Any]:
    """A valid sampled problem, as parsed YAML."""
    return {
        "robot": {"start_q": list(START_Q), "start_q_jitter": 0.1},
        "blocks": {
            "size": 0.05,
            "colors": ["red", "blue", "yellow", "green"],
            "spots": {"x": [-0.54, -0.46, -0.38], "y": [-0.2, -0.1, 0.1, 0.2]},
            "jitter_xy": 0.01,
            "yaw_range": [-0.1, 0.1],
        },
        "obstacles": [{"size": [0.08, 0.08, 0.1], "spots": [[-0.46, 0.0], [-0.38, 0.0]], "jitter_xy": 0.01}],
        "goal": {"any_stack": 2},
    }


def write(tmp_path: Path, content: dict[str, Any] | list | str, name: str = "p.yaml") -> Path:
    """Write `content` (YAML text or data) to a file under tmp_path."""
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else yaml.safe_dump(content, sort_keys=False))
    return path


def error_of(path: Path, seed: int = 0) -> ProblemError:
    """The ProblemError loading `path` raises, checked for the one-line format."""
    with pytest.raises(ProblemError) as info:
        load_problem(path, seed=seed)
    err = info.value
    text = str(err)
    assert "\n" not in text and "\r" not in text
    assert text.startswith(f"{path}: ")
    assert text == (f"{err.path}: {err.field}: {err.message}" if err.field else f"{err.path}: {err.message}")
    assert err.path == str(path)
    return err


def edited(base: Callable[[], dict[str, Any]], edit: Callable[[dict[str, Any]], Any]) -> dict[str, Any]:
    """A copy of `base()` changed in place by `edit`."""
    data = copy.deepcopy(base())
    edit(data)
    return data


# ---------------------------------------------------------------------------------------------
# The shipped problem files


def test_default_file_loads() -> None:
    p = load_problem(STACK)
    assert isinstance(p, Problem)
    assert p.name == "stack_obstacle" and p.domain == "stack" and p.seed == 0
    assert p.source == str(STACK)
    assert p.block_names == ("red", "blue", "yellow", "green")
    assert p.block("red").color == (0.85, 0.12, 0.12, 1.0)
    assert [o.name for o in p.obstacles] == ["obstacle"]
    assert p.obstacles[0].size == (0.08, 0.08, 0.10)
    assert p.goal == GoalSpec(on=(), any_stack=2)
    assert p.episode_time_limit_s == 30.0 and p.start_gripper == 0.085
    assert p.camera.pitch == pytest.approx(-math.pi / 4) and p.camera.yaw == pytest.approx(-math.pi / 2)
    assert p.camera.fov_y == pytest.approx(math.radians(40)) and (p.camera.width, p.camera.height) == (64, 64)
    assert p.table.size == (1.2, 1.2, 0.05) and p.table.center_xy == (-0.3, 0.0)


def test_same_seed_equal_different_seeds_differ() -> None:
    assert load_problem(STACK, seed=7) == load_problem(STACK, seed=7)
    problems = [load_problem(STACK, seed=s) for s in range(20)]
    assert len({(p.blocks, p.obstacles, p.start_q) for p in problems}) == 20
    assert load_problem(STACK, seed=1) != load_problem(STACK, seed=2)


@pytest.mark.parametrize("seed", range(30))
def test_blocks_on_distinct_grid_spots(seed: int) -> None:
    p = load_problem(STACK, seed=seed)
    spots = []
    for b in p.blocks:
        spot = min(GRID, key=lambda s: math.hypot(b.position[0] - s[0], b.position[1] - s[1]))
        assert abs(b.position[0] - spot[0]) <= 0.01 + EPS and abs(b.position[1] - spot[1]) <= 0.01 + EPS
        assert -0.1 <= b.yaw <= 0.1
        assert b.position[2] == pytest.approx(0.025) and b.size == 0.05
        spots.append(spot)
    assert len(set(spots)) == len(spots)


@pytest.mark.parametrize("seed", range(30))
def test_obstacle_on_one_of_seven_spots(seed: int) -> None:
    (o,) = load_problem(STACK, seed=seed).obstacles
    assert any(abs(o.position[0] - x) <= 0.01 + EPS and abs(o.position[1] - y) <= 0.01 + EPS for x, y in OBSTACLE_SPOTS)
    assert -0.3 <= o.yaw <= 0.3 and o.position[2] == pytest.approx(0.05)


def test_obstacle_visits_every_spot_and_start_q_within_jitter() -> None:
    seen = set()
    for seed in range(100):
        p = load_problem(STACK, seed=seed)
        o = p.obstacles[0]
        seen.add(min(range(7), key=lambda i: math.dist(o.position[:2], OBSTACLE_SPOTS[i])))
        assert len(p.start_q) == 6
        assert all(abs(q - q0) <= 0.25 + EPS for q, q0 in zip(p.start_q, START_Q))
    assert seen == set(range(7))


def test_stack_obstacle_valid_for_seeds_0_to_999() -> None:
    data = yaml.safe_load(STACK.read_text())
    for seed in range(1000):
        problem_from_dict(data, str(STACK), seed=seed)


def test_tower3_goal_pairs_and_loads_for_seeds_0_to_99() -> None:
    for seed in range(100):
        p = load_problem(TOWER3, seed=seed)
        assert p.goal == GoalSpec(on=(("red", "blue"), ("green", "red")), any_stack=None)
        assert p.block_names == ("red", "blue", "green")
        assert p.obstacles[0].size[2] == 0.14


def test_explicit_scene_file() -> None:
    p = load_problem(EXPLICIT, seed=0)
    other = load_problem(EXPLICIT, seed=123)  # nothing is sampled: only the seed differs
    assert (other.blocks, other.obstacles, other.start_q) == (p.blocks, p.obstacles, p.start_q)
    assert p.extras == {"sampled": False}
    assert p.block_names == ("red", "blue", "green")
    assert p.block("red").position == (-0.46, 0.15, 0.025)
    assert p.block("blue").yaw == 0.2
    assert p.obstacles == (ObstacleSpec("obstacle", (0.08, 0.08, 0.10), (-0.46, 0.0, 0.05)),)
    assert p.goal == GoalSpec(on=(("red", "blue"),))
    assert p.start_q == tuple(START_Q)


def as_explicit(p: Problem) -> dict[str, Any]:
    """The explicit-form problem data describing the scene of `p`."""
    return {
        "name": p.name,
        "table": {"size": list(p.table.size), "center_xy": list(p.table.center_xy), "top_z": p.table.top_z, "color": list(p.table.color)},
        "robot": {"start_q": list(p.start_q), "start_gripper": p.start_gripper},
        "blocks": [{"name": b.name, "color": list(b.color), "size": b.size, "position": list(b.position), "yaw": b.yaw} for b in p.blocks],
        "obstacles": [{"name": o.name, "size": list(o.size), "position": list(o.position), "yaw": o.yaw, "color": list(o.color)} for o in p.obstacles],
        "goal": {"any_stack": p.goal.any_stack} if p.goal.any_stack else {"on": [list(pair) for pair in p.goal.on]},
    }


@pytest.mark.parametrize("path,seed", [(STACK, 5), (TOWER3, 8), (EXPLICIT, 0)])
def test_explicit_round_trip(tmp_path: Path, path: Path, seed: int) -> None:
    p = load_problem(path, seed=seed)
    q = load_problem(write(tmp_path, as_explicit(p)), seed=99)
    for attr in ("name", "blocks", "obstacles", "table", "goal", "start_q", "start_gripper"):
        assert getattr(q, attr) == getattr(p, attr), attr


def test_problem_from_dict_defaults() -> None:
    data = explicit()
    del data["name"]
    p = problem_from_dict(data)
    assert p.name == "problem" and p.source == "<dict>" and p.domain == "stack" and p.episode_time_limit_s == 30.0
    assert p.block("red").color == (0.85, 0.12, 0.12, 1.0)  # palette colour of the name
    assert p.block("blue").color == (0.1, 0.2, 0.9, 1.0)  # alpha 1 added
    assert p.obstacles[0].position == (-0.46, 0.0, 0.05)


def test_name_defaults_to_file_stem(tmp_path: Path) -> None:
    data = explicit()
    del data["name"]
    assert load_problem(write(tmp_path, data, "my_task.yaml")).name == "my_task"


def test_goal_forms() -> None:
    def goal(g: dict[str, Any]) -> GoalSpec:
        return problem_from_dict(edited(explicit, lambda d: d.update(goal=g))).goal

    assert goal({"on": [["red", "blue"], ["green", "red"]]}).on == (("red", "blue"), ("green", "red"))
    assert goal({"tower": ["blue", "red", "green"]}).on == (("red", "blue"), ("green", "red"))
    assert goal({"on": ["red", "blue"], "any_stack": 3}) == GoalSpec(on=(("red", "blue"),), any_stack=3)


def test_yaml_1_2_on_key_and_exponent_floats(tmp_path: Path) -> None:
    text = yaml.safe_dump({k: v for k, v in explicit().items() if k != "goal"}, sort_keys=False)
    text += "episode_time_limit_s: 1e2\ngoal:\n  on: [red, blue]\n"
    p = load_problem(write(tmp_path, text))
    assert p.goal.on == (("red", "blue"),) and p.episode_time_limit_s == 100.0


def test_palette_names_and_rgba() -> None:
    data = edited(explicit, lambda d: d["blocks"][0].update(color="grey"))
    data["blocks"][2]["color"] = [0.1, 0.2, 0.3, 0.5]
    p = problem_from_dict(data)
    assert p.block("red").color == (0.5, 0.5, 0.5, 1.0) and p.block("green").color == (0.1, 0.2, 0.3, 0.5)


def test_spot_list_form_equals_grid_form_and_default_obstacle_names() -> None:
    grid = sampled()
    grid["obstacles"].append({"size": [0.05, 0.05, 0.05], "position": [-0.7, 0.4]})
    listed = copy.deepcopy(grid)
    listed["blocks"]["spots"] = [list(s) for s in GRID]  # the grid is x-major, like this list
    for seed in range(10):
        p = problem_from_dict(grid, seed=seed)
        assert [o.name for o in p.obstacles] == ["obstacle", "obstacle_1"]
        assert p == problem_from_dict(listed, seed=seed)


def test_separating_axis_is_exact() -> None:
    # A 45-degree block whose bounding box overlaps an axis-aligned block's, but which does not touch it.
    diamond = footprint(BlockSpec("a", (1, 0, 0, 1), 0.05, (0.0, 0.0, 0.025), math.pi / 4))
    square = footprint(BlockSpec("b", (1, 0, 0, 1), 0.05, (0.05, 0.05, 0.025)))
    assert not footprints_overlap(diamond, square)
    assert footprints_overlap(diamond, footprint(BlockSpec("c", (1, 0, 0, 1), 0.05, (0.05, 0.0, 0.025))))
    # Touching, to within 1e-9, is not overlapping; 1e-6 into each other is.
    for offset, overlap in [(0.05, False), (0.05 - 1e-10, False), (0.05 - 1e-6, True)]:
        beside = footprint(BlockSpec("d", (1, 0, 0, 1), 0.05, (0.05 + offset, 0.05, 0.025)))
        above = footprint(BlockSpec("e", (1, 0, 0, 1), 0.05, (0.05, 0.05 + offset, 0.025)))
        assert footprints_overlap(square, beside) is overlap and footprints_overlap(above, square) is overlap


def test_touching_blocks_are_allowed_rotated_clear_blocks_too() -> None:
    data = explicit()
    data["blocks"][2]["position"] = [-0.41, 0.15]  # touches red along x
    problem_from_dict(data)
    data["blocks"][0].update(position=[-0.48, -0.30], yaw=math.pi / 4)
    data["blocks"][1].update(position=[-0.43, -0.25], yaw=0.0)  # bounding boxes overlap, footprints do not
    problem_from_dict(data)


def test_objects_resting_on_each_other_or_beside_the_base_are_allowed() -> None:
    data = explicit()
    data["blocks"][2]["position"] = [-0.46, 0.15, 0.075]  # green stands on red
    data["blocks"][1]["position"] = [-0.46, 0.0, 0.125]  # blue stands on the 10 cm box
    p = problem_from_dict(data)
    assert p.block("green").position[2] == 0.075 and p.block("blue").position[2] == 0.125
    data = explicit()
    data["obstacles"][0]["position"] = [0.115, 0.0]  # its face touches the base's cylinder
    problem_from_dict(data)
    data["obstacles"][0]["position"] = [0.0, 0.0, 0.14]  # 5 mm above the base's top (z 0.085)
    problem_from_dict(data)


def test_the_base_cylinder_is_the_urdf_base_link_collision_geometry() -> None:
    import xml.etree.ElementTree as ET

    from tamp.arm.ur5 import DESCRIPTION

    link = ET.parse(MODELS / "ur5_gripper.urdf").getroot().find("link[@name='base_link']")
    (collision,) = link.findall("collision")
    cylinder = collision.find("geometry/cylinder")
    z = float(collision.find("origin").get("xyz").split()[2])
    radius, length = float(cylinder.get("radius")), float(cylinder.get("length"))
    assert DESCRIPTION.base_radius == radius
    assert DESCRIPTION.base_z == pytest.approx((z - length / 2, z + length / 2))
    assert DESCRIPTION.reach == (0.25, 0.80)  # where the UR5's problems have always put their blocks


# ---------------------------------------------------------------------------------------------
# Bad input: each case names the exact field


def _walk(data: Any, path: str) -> tuple[Any, str | int]:
    """The container holding the item at the dotted `path` (``blocks.0.size``), and its key."""
    *parents, last = [int(k) if k.isdigit() else k for k in path.split(".")]
    for key in parents:
        data = data[key]
    return data, last


def set_in(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """An edit setting the item at the dotted `path` to `value`."""
    def edit(data: dict[str, Any]) -> None:
        container, key = _walk(data, path)
        container[key] = value
    return edit


def drop(path: str) -> Callable[[dict[str, Any]], None]:
    """An edit removing the item at the dotted `path`."""
    def edit(data: dict[str, Any]) -> None:
        container, key = _walk(data, path)
        del container[key]
    return edit


BAD = [
    # unknown keys, at the top level and nested
    ("unknown top key", explicit, set_in("colour", 1), "colour", "unknown key 'colour' (allowed: name, domain, episode_time_limit_s,"),
    ("unknown table key", explicit, set_in("table", {"hieght": 1}), "table.hieght", "unknown key 'hieght' (allowed: size, center_xy, top_z, color)"),
    ("unknown camera key", explicit, set_in("camera", {"zoom": 2}), "camera.zoom", "unknown key 'zoom'"),
    ("unknown robot key", explicit, set_in("robot.q0", [0]), "robot.q0", "unknown key 'q0' (allowed: model, urdf, base, start_q, start_q_jitter, start_gripper)"),
    ("unknown block key", explicit, set_in("blocks.1.pos", [0, 0]), "blocks[1].pos", "unknown key 'pos' (allowed: name, color, size, on, position, yaw)"),
    ("unknown distribution key", sampled, set_in("blocks.jiter_xy", 0.1), "blocks.jiter_xy", "unknown key 'jiter_xy' (allowed: size, colors, held_out_colors, count, spots, jitter_xy, yaw_range)"),
    ("unknown spot grid key", sampled, set_in("blocks.spots.z", [0]), "blocks.spots.z", "unknown key 'z' (allowed: x, y)"),
    ("unknown obstacle key", explicit, set_in("obstacles.0.spin", 1), "obstacles[0].spin", "unknown key 'spin'"),
    ("unknown sampled obstacle key", sampled, set_in("obstacles.0.position", [0, 0]), "obstacles[0].position", "allowed: name, size, spots, jitter_xy, yaw_range, color"),
    ("unknown goal key", explicit, set_in("goal.above", 1), "goal.above", "unknown key 'above' (allowed: on, tower, any_stack, at_pose, random_on, random_tower, one_of)"),
    # missing keys
    ("missing robot", explicit, drop("robot"), "robot", "missing required key"),
    ("missing goal", explicit, drop("goal"), "goal", "missing required key"),
    ("missing spots", sampled, drop("blocks.spots"), "blocks.spots", "missing required key"),
    ("missing obstacle size", explicit, drop("obstacles.0.size"), "obstacles[0].size", "missing required key"),
    ("obstacle with neither", explicit, drop("obstacles.0.position"), "obstacles[0]", "needs either 'position' (explicit) or 'spots' (sampled)"),
    # wrong types
    ("string for number", explicit, set_in("robot.start_q.2", "abc"), "robot.start_q[2]", "expected a number, got 'abc'"),
    ("string for list", explicit, set_in("robot.start_q", "abc"), "robot.start_q", "expected a list of 6 numbers, got 'abc'"),
    ("number for mapping", explicit, set_in("table", 3), "table", "expected a mapping, got 3"),
    ("number for blocks", explicit, set_in("blocks", 3), "blocks", "expected a list of blocks or a block distribution (a mapping), got 3"),
    ("number for name", explicit, set_in("blocks.0.name", 5), "blocks[0].name", "expected a name (a string), got 5"),
    ("float for width", explicit, set_in("camera", {"width": 64.5}), "camera.width", "expected a whole number, got 64.5"),
    ("zero height", explicit, set_in("camera", {"height": 0}), "camera.height", "expected a whole number >= 1, got 0"),
    ("nan joint", explicit, set_in("robot.start_q.0", float("nan")), "robot.start_q[0]", "expected a finite number, got nan"),
    ("list for obstacles", explicit, set_in("obstacles", {"a": 1}), "obstacles", "expected a list of obstacles, or an obstacle distribution (a mapping with 'count'), got a mapping"),
    # bool is not a number
    ("bool time limit", explicit, set_in("episode_time_limit_s", True), "episode_time_limit_s", "expected a number, got true"),
    ("bool block size", explicit, set_in("blocks.0.size", False), "blocks[0].size", "expected a number, got false"),
    ("bool any_stack", explicit, set_in("goal", {"any_stack": True}), "goal.any_stack", "expected a whole number, got true"),
    # wrong list lengths
    ("short table size", explicit, set_in("table", {"size": [1, 2]}), "table.size", "expected a list of 3 numbers, got [1, 2]"),
    ("short start_q", explicit, set_in("robot.start_q", [0, 1, 2]), "robot.start_q", "expected a list of 6 numbers, got [0, 1, 2]"),
    ("long position", explicit, set_in("blocks.0.position", [1, 2, 3, 4]), "blocks[0].position", "expected a list of 2 or 3 numbers, got [1, 2, 3, 4]"),
    ("short colour", explicit, set_in("blocks.0.color", [1, 0]), "blocks[0].color", "expected a palette name or a list of 3 or 4 numbers (RGB or RGBA), got [1, 0]"),
    ("short spot", sampled, set_in("obstacles.0.spots.1", [-0.4]), "obstacles[0].spots[1]", "expected a list of 2 numbers, got [-0.4]"),
    ("short yaw range", sampled, set_in("blocks.yaw_range", [0.1]), "blocks.yaw_range", "expected a list of 2 numbers, got [0.1]"),
    # out-of-range values
    ("negative size", explicit, set_in("obstacles.0.size.2", -0.1), "obstacles[0].size[2]", "expected a positive number, got -0.1"),
    ("zero time limit", explicit, set_in("episode_time_limit_s", 0), "episode_time_limit_s", "expected a positive number, got 0"),
    ("negative jitter", sampled, set_in("blocks.jitter_xy", -0.01), "blocks.jitter_xy", "expected a number >= 0, got -0.01"),
    ("negative q jitter", sampled, set_in("robot.start_q_jitter", -1), "robot.start_q_jitter", "expected a number >= 0, got -1"),
    ("gripper too wide", explicit, set_in("robot.start_gripper", 0.1), "robot.start_gripper", "expected a number <= 0.085, got 0.1"),
    ("reversed yaw range", sampled, set_in("blocks.yaw_range", [0.2, -0.2]), "blocks.yaw_range", "lower bound 0.2 is above upper bound -0.2"),
    ("colour out of range", explicit, set_in("blocks.1.color.0", 2), "blocks[1].color[0]", "expected a number <= 1, got 2"),
    ("unknown colour", explicit, set_in("blocks.1.color", "pink"), "blocks[1].color", "unknown colour 'pink' (palette: red, green, blue,"),
    ("no colour", explicit, set_in("blocks.2.name", "widget"), "blocks[2].color", "no colour given and 'widget' is not a palette colour"),
    ("wide fov", explicit, set_in("camera", {"fov_y_deg": 180}), "camera.fov_y_deg", "expected a field of view below 180 degrees, got 180"),
    ("negative seed", explicit, lambda d: None, "seed", "expected a whole number >= 0, got -1"),
    # names
    ("duplicate block", explicit, set_in("blocks.2.name", "red"), "blocks[2].name", "block name 'red' is used twice"),
    ("empty block name", explicit, set_in("blocks.2.name", " "), "blocks[2].name", "expected a non-empty name"),
    ("obstacle named like a block", explicit, set_in("obstacles.0.name", "blue"), "obstacles[0].name", "obstacle name 'blue' is also a block name"),
    ("duplicate obstacle", explicit, lambda d: d["obstacles"].append({"name": "box", "size": [0.05] * 3, "position": [-0.7, 0.4]}),
     "obstacles[1].name", "obstacle name 'box' is used twice"),
    ("duplicate colour", sampled, set_in("blocks.colors", ["red", "blue", "red"]), "blocks.colors[2]", "colour 'red' is listed twice"),
    ("duplicate spot", sampled, set_in("obstacles.0.spots", [[-0.46, 0.0], [-0.46, 0.0]]), "obstacles[0].spots", "spot [-0.46, 0.0] is listed twice"),
    # goals
    ("unknown block in on", explicit, set_in("goal.on", ["red", "pink"]), "goal.on[1]", "unknown block 'pink' (blocks: red, blue, green)"),
    ("unknown block in on list", explicit, set_in("goal.on", [["red", "blue"], ["pink", "red"]]), "goal.on[1][0]", "unknown block 'pink'"),
    ("unknown block in tower", explicit, set_in("goal", {"tower": ["red", "blue", "pink"]}), "goal.tower[2]", "unknown block 'pink'"),
    ("block on itself", explicit, set_in("goal.on", ["red", "red"]), "goal.on", "block 'red' cannot be on itself"),
    ("block on itself in list", explicit, set_in("goal.on", [["red", "blue"], ["green", "green"]]), "goal.on[1]", "block 'green' cannot be on itself"),
    ("block under two", explicit, set_in("goal.on", [["red", "blue"], ["green", "blue"]]), "goal.on[1]", "block 'blue' cannot be under both 'red' and 'green'"),
    ("block on two", explicit, set_in("goal.on", [["red", "blue"], ["red", "green"]]), "goal.on[1]", "block 'red' cannot be on both 'blue' and 'green'"),
    ("goal cycle", explicit, set_in("goal.on", [["red", "blue"], ["blue", "red"]]), "goal.on[1]", "cycle"),
    ("bad pair", explicit, set_in("goal.on", [["red", "blue", "green"]]), "goal.on[0]", "expected a [top, bottom] pair of block names, got ['red', 'blue', 'green']"),
    ("tower twice", explicit, set_in("goal", {"tower": ["red", "blue", "red"]}), "goal.tower[2]", "block 'red' appears twice in the tower"),
    ("tower of one", explicit, set_in("goal", {"tower": ["red"]}), "goal.tower", "expected a list of block names, bottom to top (at least 2 items), got ['red']"),
    ("empty spot list", sampled, set_in("blocks.spots", []), "blocks.spots", "(not empty), got []"),
    ("empty block list", explicit, set_in("blocks", []), "blocks", "expected at least one block"),
    ("tower and on", explicit, set_in("goal.tower", ["red", "blue"]), "goal.tower", "'tower' cannot be combined with 'on' or 'any_stack'"),
    ("empty goal", explicit, set_in("goal", {}), "goal", "expected one of on, tower, any_stack"),
    ("any_stack too big", explicit, set_in("goal", {"any_stack": 4}), "goal.any_stack", "a tower of 4 needs more blocks than the 3 there are"),
    ("any_stack of one", explicit, set_in("goal", {"any_stack": 1}), "goal.any_stack", "expected a whole number >= 2, got 1"),
    # the scene
    ("overlapping blocks", explicit, set_in("blocks.2.position", [-0.43, 0.17]), "blocks[2].position",
     "block 'green' overlaps block 'red' (blocks[0].position)"),
    ("rotated overlap", explicit, lambda d: d["blocks"][2].update(position=[-0.405, 0.15], yaw=0.5), "blocks[2].position",
     "block 'green' overlaps block 'red'"),
    ("block on obstacle", explicit, set_in("blocks.0.position", [-0.46, 0.06]), "blocks[0].position",
     "block 'red' overlaps obstacle 'box' (obstacles[0].position)"),
    ("sampled overlap", sampled, set_in("blocks.spots", [[-0.46, 0.15], [-0.46, 0.18], [-0.46, 0.21], [-0.46, 0.24]]), "blocks[",
     "overlaps block"),
    ("sampled block on obstacle", sampled, lambda d: (set_in("blocks.spots", FOUR_SPOTS)(d), set_in("obstacles.0.spots", [FOUR_SPOTS[2]])(d)),
     "blocks[", "overlaps obstacle 'obstacle' (obstacles[0]); sampled with seed 0"),
    ("explicit block on sampled obstacle", explicit, set_in("obstacles.0", {"size": [0.08, 0.08, 0.1], "spots": [[-0.46, 0.12]]}),
     "blocks[0].position", "block 'red' overlaps obstacle 'obstacle' (obstacles[0]); sampled with seed 0"),
    ("block off the table", explicit, set_in("table", {"size": [0.3, 1.2, 0.05]}), "blocks[0].position",
     "block 'red' is not fully on the table (x -0.45..-0.15, y -0.6..0.6)"),
    ("block half off the table", explicit, set_in("blocks.1.position", [-0.46, -0.59]), "blocks[1].position", "block 'blue' is not fully on the table"),
    ("obstacle off the table", explicit, set_in("obstacles.0.position", [-0.46, 0.58]), "obstacles[0].position", "obstacle 'box' is not fully on the table"),
    ("block below the table", explicit, set_in("blocks.0.position", [-0.46, 0.15, 0.0]), "blocks[0].position", "block 'red' reaches below the table top (z = 0)"),
    ("block out of reach", explicit, set_in("blocks.1.position", [-0.85, 0.0]), "blocks[1].position",
     "block 'blue' is out of reach of the UR5 (0.85 m from the base; reachable 0.25-0.80 m)"),
    ("block too close", explicit, set_in("blocks.1.position", [-0.2, 0.0]), "blocks[1].position",
     "block 'blue' is out of reach of the UR5 (0.20 m from the base; reachable 0.25-0.80 m)"),
    ("obstacle on the robot base", explicit, set_in("obstacles.0.position", [0.0, 0.1]), "obstacles[0].position",
     "obstacle 'box' overlaps the UR5 base (a cylinder of radius 0.075 m at the origin"),
    ("rotated obstacle corner in the base", explicit, lambda d: d["obstacles"][0].update(position=[0.1, 0.0], yaw=math.pi / 4),
     "obstacles[0].position", "obstacle 'box' overlaps the UR5 base"),
    ("sampled obstacle on the base", sampled, set_in("obstacles.0.spots", [[-0.08, 0.05]]), "obstacles[0]",
     "obstacle 'obstacle' overlaps the UR5 base (a cylinder of radius 0.075 m at the origin, z 0.005..0.085); sampled with seed 0"),
    ("large block on the base", explicit, lambda d: d["blocks"][1].update(position=[-0.3, 0.0], size=0.5), "blocks[1].position",
     "block 'blue' overlaps the UR5 base"),
    ("block sunk into a block", explicit, set_in("blocks.2.position", [-0.46, 0.15, 0.07]), "blocks[2].position",
     "block 'green' overlaps block 'red' (blocks[0].position)"),
    ("block sunk into the obstacle", explicit, set_in("blocks.0.position", [-0.46, 0.0, 0.12]), "blocks[0].position",
     "block 'red' overlaps obstacle 'box' (obstacles[0].position)"),
    ("too many blocks", explicit, set_in("blocks", [{"name": f"b{i}", "color": "red", "position": [-0.46, 0.0]}
                                                    for i in range(101)]), "blocks", "too many blocks: 101 (at most 100)"),
    ("too many colours", sampled, set_in("blocks.colors", {f"c{i}": "red" for i in range(101)}), "blocks.colors",
     "too many blocks: 101 (at most 100)"),
    ("too many obstacles", explicit, set_in("obstacles", [{"size": [0.01] * 3, "position": [-0.6, 0.4]}] * 101),
     "obstacles", "too many obstacles: 101 (at most 100)"),
    ("too few spots", sampled, set_in("blocks.spots", [[-0.46, 0.15], [-0.46, -0.15]]), "blocks.spots",
     "2 spots for 4 blocks; need at least one spot per block"),
]


@pytest.mark.parametrize("name,base,edit,field,message", BAD, ids=[case[0] for case in BAD])
def test_bad_input(tmp_path: Path, name: str, base: Callable, edit: Callable, field: str, message: str) -> None:
    path = write(tmp_path, edited(base, edit))
    err = error_of(path, seed=-1 if name == "negative seed" else 0)
    if field.endswith("["):
        assert err.field.startswith(field) and err.field.endswith("]")
    else:
        assert err.field == field
    assert message in err.message


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    err = error_of(path)
    assert err.field == "" and err.message.startswith("no such file (shipped problems: ")
    assert str(err) == f"{path}: {err.message}" and "stack_obstacle" in err.message


@pytest.mark.parametrize(
    "text,message",
    [
        ("name: x\nrobot:\n  start_q: [1, 2\nblocks: []\n", "invalid YAML at line 4"),
        ("robot:\n  start_q: [0, 0, 0, 0, 0, 0]\n   goal: 1\n", "invalid YAML at line 3"),
        ("name: a\nname: b\n", "invalid YAML at line 2, column 1: duplicate key 'name'"),
    ],
)
def test_invalid_yaml(tmp_path: Path, text: str, message: str) -> None:
    err = error_of(write(tmp_path, text))
    assert err.field == "" and err.message.startswith(message)


@pytest.mark.parametrize(
    "text,message",
    [
        ("- a\n- b\n", "expected a mapping at the top level, got ['a', 'b']"),
        ("just text\n", "expected a mapping at the top level, got 'just text'"),
        ("", "the file is empty; expected a mapping at the top level"),
    ],
)
def test_top_level_not_a_mapping(tmp_path: Path, text: str, message: str) -> None:
    err = error_of(write(tmp_path, text))
    assert err.field == "" and err.message == message


def test_directory_is_not_a_file(tmp_path: Path) -> None:
    assert error_of(tmp_path).message == "is a directory, not a file"


def test_sampled_error_names_seed() -> None:
    data = sampled()
    data["blocks"]["spots"] = FOUR_SPOTS
    data["obstacles"][0]["spots"] = [FOUR_SPOTS[0]]
    with pytest.raises(ProblemError) as info:
        problem_from_dict(data, "mem.yaml", seed=4)
    assert str(info.value).startswith("mem.yaml: blocks[") and str(info.value).endswith("; sampled with seed 4")


def test_problem_error_is_a_value_error_and_pickles() -> None:
    err = ProblemError("a.yaml", "blocks[0].size", "expected a number,\ngot 'x'")
    assert isinstance(err, ValueError)
    assert str(err) == "a.yaml: blocks[0].size: expected a number, got 'x'"
    again = pickle.loads(pickle.dumps(err))
    assert (again.path, again.field, again.message, str(again)) == (err.path, err.field, err.message, str(err))
    assert str(ProblemError("a.yaml", "", "whole file")) == "a.yaml: whole file"  # no placeholder field
    assert str(ProblemError("a.yaml", "-", "whole file")) == "a.yaml: whole file"


def test_the_old_time_limit_key_is_read_as_episode_time_limit_s_with_a_deprecation_line(capsys):
    data = read_yaml(ROOT / "problems/explicit_scene.yaml")
    data["time_limit_s"] = data.pop("episode_time_limit_s") + 5
    p = problem_from_dict(data, "old.yaml")
    assert p.episode_time_limit_s == 35.0
    assert capsys.readouterr().err.strip() == "old.yaml: time_limit_s: deprecated name, read as 'episode_time_limit_s'"
    data["episode_time_limit_s"] = 30
    with pytest.raises(ProblemError, match="^old.yaml: time_limit_s: is the old name of 'episode_time_limit_s'"):
        problem_from_dict(data, "old.yaml")


@pytest.mark.parametrize("position", [[-0.85, 0.0, 0.025], [0.0, -0.12, 0.025]], ids=["far", "over_the_base"])
def test_an_at_pose_goal_out_of_reach_is_refused_before_any_search(tmp_path, position) -> None:
    """It was found only after the search's whole budget (21 s); now one line names the goal, as an
    out-of-reach block's does."""
    data = edited(explicit, lambda d: d.update(goal={"at_pose": [{"object": "red", "position": position}]}))
    err = error_of(write(tmp_path, data))
    assert err.field == "goal.at_pose[0].position" and "is out of reach of the UR5" in err.message


def test_an_at_pose_goal_too_high_for_the_arm_is_refused_and_one_within_reach_loads(tmp_path) -> None:
    """On a 0.4 m high table the UR5 reaches less far from above: 0.75 m out is refused, 0.6 m loads."""
    def at(x: float) -> dict[str, Any]:
        return {"name": "high", "robot": {"start_q": list(START_Q)},
                "surfaces": [{"name": "high", "size": [0.4, 0.6, 0.05], "center_xy": [-0.65, 0.0], "top_z": 0.4}],
                "blocks": [{"name": "red", "on": "high", "position": [-0.55, 0.15]}],
                "goal": {"at_pose": [{"object": "red", "position": [x, 0.0, 0.425]}]}}
    err = error_of(write(tmp_path, at(-0.75)))
    assert err.field == "goal.at_pose[0].position" and "out of reach" in err.message
    assert load_problem(write(tmp_path, at(-0.6), "near.yaml")).goal.at_pose[0].position[0] == -0.6


def test_the_domain_key_is_read_once_by_the_loader_that_chooses_the_parser():
    """problem_from_dict reads `domain:` (default stack) and hands the file to that domain's parser; the stacking
    parser reads no `domain:` of its own: its problems are the stack domain's."""
    from tamp.domains.stack.problem import parse_stack

    assert problem_from_dict({**explicit(), "domain": "stack"}).domain == "stack"
    assert problem_from_dict(explicit()).domain == "stack"
    assert parse_stack({**explicit(), "domain": "elsewhere"}, "<w>", 0).domain == "stack"


def test_a_problems_extras_are_built_with_it_and_read_only():
    """`Problem.extras` (tamp.types.Extras) is fixed when the problem is built: a mapping nobody writes to later."""
    p = load_problem(STACK, seed=3)
    assert p.extras == {"sampled": True} and load_problem(EXPLICIT).extras == {"sampled": False}
    with pytest.raises(TypeError):
        p.extras["format"] = "drake-tamp"
    assert not hasattr(p.extras, "update") and pickle.loads(pickle.dumps(p)).extras == p.extras
