"""The stacking problem's schema: table, camera, robot start, blocks, obstacles and goal, sampled.

Blocks and obstacles are either given explicitly or as a distribution (spots to choose from,
jitter, yaw range); distributions are sampled with ``numpy.random.default_rng(seed)``, so the
same file and seed always give the same `Problem`. ``problems/stack_obstacle.yaml`` is a
commented example. Mistakes raise `tamp.schema.ProblemError` (one line, file and field).
"""
from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple, NoReturn

import numpy as np

from ...robots.ur5 import GRIPPER_MAX
from ...schema import (
    PALETTE,
    Where,
    describe,
    expect_color,
    expect_int,
    expect_list,
    expect_mapping,
    expect_number,
    expect_range,
    expect_spots,
    expect_str,
    expect_vec,
    get_field,
    renamed_key,
    number,
    parse_camera,
    vec,
)
from .footprints import TOUCH_TOL, boxes_overlap, extents_overlap, footprint, footprint_distance, z_extent
from ...types import RGBA
from .types import BlockSpec, CameraSpec, GoalSpec, ObstacleSpec, Problem, TableSpec, Vec3

__all__ = ["parse_stack"]

REACH_M = (0.25, 0.80)  # horizontal distance from the UR5 base (at the origin) it can work at
# The UR5's base link, welded at the origin: tamp/models/ur5_gripper.urdf, base_link's collision
# cylinder (radius 0.075, length 0.08, centred 0.045 above the link frame).
BASE_RADIUS_M = 0.075
BASE_Z_M = (0.005, 0.085)
MAX_BLOCKS = 100  # blocks in a problem (the shipped ones have 3 or 4); every pair is checked
MAX_OBSTACLES = 100
NUM_JOINTS = 6
DEFAULT_BLOCK_SIZE = 0.05
DEFAULT_EPISODE_TIME_LIMIT_S = 30.0  # s of executed motion an episode may take (the papers' time-out)

TOP_KEYS = ("name", "domain", "episode_time_limit_s", "table", "camera", "robot", "blocks", "obstacles", "goal")
TABLE_KEYS = ("size", "center_xy", "top_z", "color")
ROBOT_KEYS = ("start_q", "start_q_jitter", "start_gripper")
BLOCK_DIST_KEYS = ("size", "colors", "spots", "jitter_xy", "yaw_range")
BLOCK_KEYS = ("name", "color", "size", "position", "yaw")
OBSTACLE_KEYS = ("name", "size", "position", "yaw", "color")
OBSTACLE_DIST_KEYS = ("name", "size", "spots", "jitter_xy", "yaw_range", "color")
GOAL_KEYS = ("on", "tower", "any_stack")


# --------------------------------------------------------------------------------------------
# Sections


@dataclass(frozen=True)
class _Robot:
    """The robot section before sampling."""

    start_q: tuple[float, ...]
    jitter: float
    gripper: float


@dataclass(frozen=True)
class _Spread:
    """Where a sampled object may go: candidate spots, jitter on x and y, and a yaw range."""

    spots: tuple[tuple[float, float], ...]
    jitter_xy: float
    yaw_range: tuple[float, float]


class _Placed(NamedTuple):
    """A block or obstacle in the scene, with the field an error about it should name."""

    spec: BlockSpec | ObstacleSpec
    where: Where
    sampled: bool


def parse_table(value: Any, where: Where) -> TableSpec:
    """The ``table`` section."""
    data = expect_mapping(value, where, TABLE_KEYS)
    base = TableSpec()
    return TableSpec(
        size=get_field(data, "size", where, vec(3, positive=True), base.size),
        center_xy=get_field(data, "center_xy", where, vec(2), base.center_xy),
        top_z=get_field(data, "top_z", where, expect_number, base.top_z),
        color=get_field(data, "color", where, expect_color, base.color),
    )


def parse_robot(value: Any, where: Where) -> _Robot:
    """The ``robot`` section."""
    data = expect_mapping(value, where, ROBOT_KEYS, required=("start_q",))
    return _Robot(
        start_q=expect_vec(data["start_q"], where.at("start_q"), NUM_JOINTS),
        jitter=get_field(data, "start_q_jitter", where, number(minimum=0.0), 0.0),
        gripper=get_field(data, "start_gripper", where, number(minimum=0.0, maximum=GRIPPER_MAX), GRIPPER_MAX),
    )


def parse_spread(data: dict[str, Any], where: Where) -> _Spread:
    """The ``spots``, ``jitter_xy`` and ``yaw_range`` keys of a sampled block set or obstacle."""
    return _Spread(
        spots=expect_spots(data["spots"], where.at("spots")),
        jitter_xy=get_field(data, "jitter_xy", where, number(minimum=0.0), 0.0),
        yaw_range=get_field(data, "yaw_range", where, expect_range, (0.0, 0.0)),
    )


def parse_position(value: Any, where: Where, rest_z: float) -> Vec3:
    """[x, y] (resting at height `rest_z`) or [x, y, z]."""
    xyz = expect_vec(value, where, (2, 3))
    return (xyz[0], xyz[1], xyz[2] if len(xyz) == 3 else rest_z)


def parse_block_colors(value: Any, where: Where) -> list[tuple[str, RGBA]]:
    """The ``colors`` of a block distribution: a mapping name -> colour, or palette names."""
    if isinstance(value, dict):
        expect_mapping(value, where, allowed=list(value))
        if not value:
            where.fail("expected at least one colour")
        _at_most(value, MAX_BLOCKS, "blocks", where)
        names = [expect_str(name, where) for name in value]
        return [(name, expect_color(value[name], where.at(name), default_name=name)) for name in names]
    names = expect_list(value, where, "a mapping of colour names to colours, or a list of palette names", 1)
    _at_most(names, MAX_BLOCKS, "blocks", where)
    result, seen = [], set()
    for i, name in enumerate(names):
        result.append((expect_str(name, where.at(i)), expect_color(name, where.at(i))))
        if name in seen:
            where.at(i).fail(f"colour {name!r} is listed twice")
        seen.add(name)
    return result


def _at_most(items: Sequence[Any] | dict, limit: int, what: str, where: Where) -> None:
    """Fail when there are more than `limit` items (the scene checks compare every pair)."""
    if len(items) > limit:
        where.fail(f"too many {what}: {len(items)} (at most {limit})")


def sample_blocks(value: Any, where: Where, table: TableSpec, rng: np.random.Generator) -> list[_Placed]:
    """A block distribution (the mapping form of ``blocks``), sampled."""
    data = expect_mapping(value, where, BLOCK_DIST_KEYS, required=("colors", "spots"))
    size = get_field(data, "size", where, number(positive=True), DEFAULT_BLOCK_SIZE)
    colors = parse_block_colors(data["colors"], where.at("colors"))
    spread = parse_spread(data, where)
    if len(spread.spots) < len(colors):
        where.at("spots").fail(
            f"{len(spread.spots)} spots for {len(colors)} blocks; need at least one spot per block"
        )
    chosen = rng.choice(len(spread.spots), size=len(colors), replace=False)
    blocks = []
    for (name, color), spot in zip(colors, chosen):
        xy, yaw = _jitter(spread, int(spot), rng)
        position = (xy[0], xy[1], table.top_z + size / 2)
        blocks.append(_Placed(BlockSpec(name, color, size, position, yaw), where.named(name), True))
    return blocks


def _jitter(spread: _Spread, spot: int, rng: np.random.Generator) -> tuple[tuple[float, float], float]:
    """Spot number `spot` moved by up to the jitter on x and y, and a yaw from the range."""
    dx, dy = rng.uniform(-spread.jitter_xy, spread.jitter_xy, size=2)
    x, y = spread.spots[spot]
    return (float(x + dx), float(y + dy)), float(rng.uniform(*spread.yaw_range))


def parse_explicit_blocks(value: list[Any], where: Where, table: TableSpec) -> list[_Placed]:
    """The list form of ``blocks``."""
    if not value:
        where.fail("expected at least one block")
    _at_most(value, MAX_BLOCKS, "blocks", where)
    blocks = []
    for i, item in enumerate(value):
        w = where.at(i)
        data = expect_mapping(item, w, BLOCK_KEYS, required=("name", "position"))
        name = expect_str(data["name"], w.at("name"))
        color = expect_color(data.get("color"), w.at("color"), default_name=name)
        size = get_field(data, "size", w, number(positive=True), DEFAULT_BLOCK_SIZE)
        position = parse_position(data["position"], w.at("position"), table.top_z + size / 2)
        yaw = get_field(data, "yaw", w, expect_number, 0.0)
        blocks.append(_Placed(BlockSpec(name, color, size, position, yaw), w.at("position"), False))
    return blocks


def parse_blocks(value: Any, where: Where, table: TableSpec, rng: np.random.Generator) -> list[_Placed]:
    """The ``blocks`` section, either form; block names must be unique."""
    if isinstance(value, (list, tuple)):
        blocks = parse_explicit_blocks(list(value), where, table)
    elif isinstance(value, dict):
        blocks = sample_blocks(value, where, table, rng)
    else:
        where.fail(f"expected a list of blocks or a block distribution (a mapping), got {describe(value)}")
    seen: set[str] = set()
    for i, block in enumerate(blocks):
        if block.spec.name in seen:
            where.at(i).at("name").fail(f"block name {block.spec.name!r} is used twice")
        seen.add(block.spec.name)
    return blocks


def parse_obstacle(item: Any, where: Where, index: int, table: TableSpec, rng: np.random.Generator) -> _Placed:
    """One item of ``obstacles``, explicit (with ``position``) or sampled (with ``spots``)."""
    sampled = isinstance(item, dict) and "spots" in item
    data = expect_mapping(item, where, OBSTACLE_DIST_KEYS if sampled else OBSTACLE_KEYS, required=("size",))
    if not sampled and "position" not in data:
        where.fail("an obstacle needs either 'position' (explicit) or 'spots' (sampled)")
    name = get_field(data, "name", where, expect_str, "obstacle" if index == 0 else f"obstacle_{index}")
    size = expect_vec(data["size"], where.at("size"), 3, positive=True)
    color = get_field(data, "color", where, expect_color, ObstacleSpec.color)
    rest_z = table.top_z + size[2] / 2
    if sampled:
        spread = parse_spread(data, where)
        xy, yaw = _jitter(spread, int(rng.integers(len(spread.spots))), rng)
        return _Placed(ObstacleSpec(name, size, (xy[0], xy[1], rest_z), yaw, color), where, True)
    position = parse_position(data["position"], where.at("position"), rest_z)
    yaw = get_field(data, "yaw", where, expect_number, 0.0)
    return _Placed(ObstacleSpec(name, size, position, yaw, color), where.at("position"), False)


def parse_obstacles(
    value: Any, where: Where, table: TableSpec, rng: np.random.Generator, block_names: Collection[str]
) -> list[_Placed]:
    """The ``obstacles`` list; names unique and distinct from block names."""
    items = expect_list(value, where, "a list of obstacles")
    _at_most(items, MAX_OBSTACLES, "obstacles", where)
    obstacles, seen, blocks = [], set(), set(block_names)
    for i, item in enumerate(items):
        obstacle = parse_obstacle(item, where.at(i), i, table, rng)
        name = obstacle.spec.name
        if name in blocks:
            where.at(i).at("name").fail(f"obstacle name {name!r} is also a block name")
        if name in seen:
            where.at(i).at("name").fail(f"obstacle name {name!r} is used twice")
        seen.add(name)
        obstacles.append(obstacle)
    return obstacles


def parse_goal(value: Any, where: Where, block_names: Sequence[str]) -> GoalSpec:
    """The ``goal`` section: ``on`` pairs, a ``tower`` (bottom to top), and/or ``any_stack``."""
    data = expect_mapping(value, where, GOAL_KEYS)
    if not data:
        where.fail(f"expected one of {', '.join(GOAL_KEYS)}")
    if "tower" in data and len(data) > 1:
        where.at("tower").fail("'tower' cannot be combined with 'on' or 'any_stack'")
    pairs: list[tuple[tuple[str, str], Where]] = []
    if "on" in data:
        pairs = _goal_on_pairs(data["on"], where.at("on"), block_names)
    if "tower" in data:
        pairs = _goal_tower_pairs(data["tower"], where.at("tower"), block_names)
    _check_goal_pairs(pairs)
    any_stack = None
    if "any_stack" in data:
        any_stack = expect_int(data["any_stack"], where.at("any_stack"), minimum=2)
        if any_stack > len(block_names):
            where.at("any_stack").fail(
                f"a tower of {any_stack} needs more blocks than the {len(block_names)} there are"
            )
    return GoalSpec(on=tuple(pair for pair, _ in pairs), any_stack=any_stack)


def _goal_name(value: Any, where: Where, block_names: Sequence[str]) -> str:
    """A block name used in the goal."""
    name = expect_str(value, where)
    if name not in block_names:
        where.fail(f"unknown block {name!r} (blocks: {', '.join(block_names)})")
    return name


def _goal_pair(value: Any, where: Where, block_names: Sequence[str]) -> tuple[str, str]:
    """A [top, bottom] pair."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        where.fail(f"expected a [top, bottom] pair of block names, got {describe(value)}")
    return (_goal_name(value[0], where.at(0), block_names), _goal_name(value[1], where.at(1), block_names))


def _goal_on_pairs(value: Any, where: Where, block_names: Sequence[str]) -> list[tuple[tuple[str, str], Where]]:
    """``on``: one [top, bottom] pair or a list of them."""
    if isinstance(value, (list, tuple)) and len(value) == 2 and all(isinstance(v, str) for v in value):
        return [(_goal_pair(value, where, block_names), where)]
    items = expect_list(value, where, "a [top, bottom] pair or a list of pairs", 1)
    return [(_goal_pair(item, where.at(i), block_names), where.at(i)) for i, item in enumerate(items)]


def _goal_tower_pairs(value: Any, where: Where, block_names: Sequence[str]) -> list[tuple[tuple[str, str], Where]]:
    """``tower``: block names bottom to top, turned into (top, bottom) pairs."""
    items = expect_list(value, where, "a list of block names, bottom to top", 2)
    names = [_goal_name(v, where.at(i), block_names) for i, v in enumerate(items)]
    for i, name in enumerate(names):
        if name in names[:i]:
            where.at(i).fail(f"block {name!r} appears twice in the tower")
    return [((names[i + 1], names[i]), where.at(i + 1)) for i in range(len(names) - 1)]


def _check_goal_pairs(pairs: list[tuple[tuple[str, str], Where]]) -> None:
    """No block on itself, on two blocks, or under two blocks, and no cycles."""
    below: dict[str, str] = {}
    above: dict[str, str] = {}
    for (top, bottom), where in pairs:
        if top == bottom:
            where.fail(f"block {top!r} cannot be on itself")
        if top in below:
            where.fail(f"block {top!r} cannot be on both {below[top]!r} and {bottom!r}")
        if bottom in above:
            where.fail(f"block {bottom!r} cannot be under both {above[bottom]!r} and {top!r}")
        below[top], above[bottom] = bottom, top
        name = bottom
        while name != top and name in below:
            name = below[name]
        if name == top:
            where.fail(f"the goal pairs form a cycle through {top!r}")


def sample_start_q(robot: _Robot, rng: np.random.Generator) -> tuple[float, ...]:
    """The start configuration, each joint moved by up to the jitter."""
    noise = rng.uniform(-robot.jitter, robot.jitter, size=len(robot.start_q))
    return tuple(float(q + d) for q, d in zip(robot.start_q, noise))


# --------------------------------------------------------------------------------------------
# Scene geometry


def _kind(spec: BlockSpec | ObstacleSpec) -> str:
    """'block' or 'obstacle'."""
    return "block" if isinstance(spec, BlockSpec) else "obstacle"


def check_scene(blocks: list[_Placed], obstacles: list[_Placed], table: TableSpec, seed: int) -> None:
    """Every object on the table and clear of the robot's base, every block within reach and clear
    of the others. Objects are compared in space: side by side, or one resting on another, is fine;
    interpenetrating is not."""
    half = np.array(table.size[:2]) / 2
    lo, hi = np.array(table.center_xy) - half, np.array(table.center_xy) + half
    shapes = {id(p): footprint(p.spec) for p in blocks + obstacles}

    def fail(placed: _Placed, message: str, other: _Placed | None = None) -> NoReturn:
        """Fail about `placed` (and `other`), saying which seed sampled them if one was sampled."""
        sampled = placed.sampled or (other is not None and other.sampled)
        placed.where.fail(message + (f"; sampled with seed {seed}" if sampled else ""))

    for placed in blocks + obstacles:
        spec, corners = placed.spec, shapes[id(placed)]
        if (corners < lo - TOUCH_TOL).any() or (corners > hi + TOUCH_TOL).any():
            fail(placed, f"{_kind(spec)} {spec.name!r} is not fully on the table "
                 f"(x {lo[0]:g}..{hi[0]:g}, y {lo[1]:g}..{hi[1]:g})")
        if z_extent(spec)[0] < table.top_z - TOUCH_TOL:
            fail(placed, f"{_kind(spec)} {spec.name!r} reaches below the table top (z = {table.top_z:g})")
        if footprint_distance(spec) < BASE_RADIUS_M - TOUCH_TOL and extents_overlap(z_extent(spec), BASE_Z_M):
            fail(placed, f"{_kind(spec)} {spec.name!r} overlaps the UR5 base (a cylinder of radius "
                 f"{BASE_RADIUS_M:g} m at the origin, z {BASE_Z_M[0]:g}..{BASE_Z_M[1]:g})")
    for block in blocks:
        distance = math.hypot(*block.spec.position[:2])
        if not REACH_M[0] <= distance <= REACH_M[1]:
            fail(block, f"block {block.spec.name!r} is out of reach of the UR5 ({distance:.2f} m from the base; "
                 f"reachable {REACH_M[0]:.2f}-{REACH_M[1]:.2f} m)")
    for i, block in enumerate(blocks):
        for other in blocks[:i] + obstacles:
            if boxes_overlap(block.spec, other.spec, shapes[id(block)], shapes[id(other)]):
                fail(block, f"block {block.spec.name!r} overlaps {_kind(other.spec)} {other.spec.name!r} "
                     f"({other.where.field})", other)


def parse_stack(data: dict, source: str, seed: int) -> Problem:
    """The stacking domain's schema (a top-level mapping already checked by problem_from_dict)."""
    root = Where(str(source))
    data = renamed_key(data, "time_limit_s", "episode_time_limit_s", root)
    expect_mapping(data, root, TOP_KEYS, required=("robot", "blocks", "goal"))
    default_name = "problem" if str(source).startswith("<") else Path(str(source)).stem
    name = get_field(data, "name", root, expect_str, default_name)
    domain = get_field(data, "domain", root, expect_str, "stack")
    episode_limit = get_field(data, "episode_time_limit_s", root, number(positive=True), DEFAULT_EPISODE_TIME_LIMIT_S)
    table = get_field(data, "table", root, parse_table, TableSpec())
    camera = get_field(data, "camera", root, parse_camera, CameraSpec())
    robot = parse_robot(data["robot"], root.at("robot"))
    rng = np.random.default_rng(int(seed))
    blocks = parse_blocks(data["blocks"], root.at("blocks"), table, rng)
    names = [b.spec.name for b in blocks]
    goal = parse_goal(data["goal"], root.at("goal"), names)
    obstacles = get_field(data, "obstacles", root, lambda v, w: parse_obstacles(v, w, table, rng, names), [])
    check_scene(blocks, obstacles, table, int(seed))
    return Problem(
        name=name,
        source=str(source),
        seed=int(seed),
        blocks=tuple(b.spec for b in blocks),
        obstacles=tuple(o.spec for o in obstacles),
        table=table,
        camera=camera,
        goal=goal,
        start_q=sample_start_q(robot, rng),
        start_gripper=robot.gripper,
        episode_time_limit_s=episode_limit,
        domain=domain,
        extras={"sampled": any(p.sampled for p in blocks + obstacles) or robot.jitter > 0},
    )


def scene_data(problem: Problem) -> dict:
    """The problem as an explicit problem file's data: every pose given, nothing sampled, so
    `parse_stack(scene_data(p), ...)` gives back the same scene (blocks, obstacles, start, goal)."""
    f = lambda x: float(x)  # noqa: E731  (plain floats for YAML)
    t, c = problem.table, problem.camera
    return {
        "name": problem.name,
        "domain": problem.domain,
        "episode_time_limit_s": f(problem.episode_time_limit_s),
        "table": {"size": [f(x) for x in t.size], "center_xy": [f(x) for x in t.center_xy], "top_z": f(t.top_z),
                  "color": [f(x) for x in t.color]},
        "camera": {"target": [f(x) for x in c.target], "distance": f(c.distance), "pitch_deg": math.degrees(c.pitch),
                   "yaw_deg": math.degrees(c.yaw), "fov_y_deg": math.degrees(c.fov_y), "width": int(c.width),
                   "height": int(c.height)},
        "robot": {"start_q": [f(x) for x in problem.start_q], "start_gripper": f(problem.start_gripper)},
        "blocks": [{"name": b.name, "color": [f(x) for x in b.color], "size": f(b.size),
                    "position": [f(x) for x in b.position], "yaw": f(b.yaw)} for b in problem.blocks],
        "obstacles": [{"name": o.name, "size": [f(x) for x in o.size], "position": [f(x) for x in o.position],
                       "yaw": f(o.yaw), "color": [f(x) for x in o.color]} for o in problem.obstacles],
        "goal": {**({"on": [list(pair) for pair in problem.goal.on]} if problem.goal.on else {}),
                 **({"any_stack": int(problem.goal.any_stack)} if problem.goal.any_stack else {})},
    }
