"""The stacking problem's schema: table, camera, robot start, blocks, obstacles and goal, sampled.

Blocks and obstacles are either given explicitly or as a distribution: spots to choose from
(with jitter and a yaw range), or continuous positions in an area (rejection-sampled with a minimum
spacing or clearance); block colours may be drawn from a palette with held-out colours, and the
goal may be drawn too (random pairs or towers, one of several goals). Distributions are sampled
with ``numpy.random.default_rng(seed)``, so the same file, seed and split always give the same
`Problem`. ``problems/stack_obstacle.yaml`` and ``problems/stack_random.yaml`` are commented
examples. Mistakes raise `tamp.schema.ProblemError` (one line, file and field).
"""
from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple, NoReturn

import numpy as np

from ...arm.ur5 import GRIPPER_MAX
from ...schema import SPLITS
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
from .footprints import (TOUCH_TOL, boxes_overlap, extents_overlap, footprint, footprint_distance, footprint_gap,
                         z_extent)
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
BLOCK_SPOT_KEYS = ("size", "colors", "held_out_colors", "count", "spots", "jitter_xy", "yaw_range")
BLOCK_AREA_KEYS = ("size", "colors", "held_out_colors", "count", "area", "min_spacing", "yaw_range")
BLOCK_KEYS = ("name", "color", "size", "position", "yaw")
OBSTACLE_KEYS = ("name", "size", "position", "yaw", "color")
OBSTACLE_DIST_KEYS = ("name", "size", "spots", "jitter_xy", "yaw_range", "color")
OBSTACLE_SET_KEYS = ("count", "name", "size_min", "size_max", "area", "clearance", "yaw_range", "color")
AREA_KEYS = ("x", "y", "reach")
GOAL_KEYS = ("on", "tower", "any_stack", "random_on", "random_tower", "one_of")
MAX_TRIES = 2000  # rejection-sampling draws for one block or obstacle before the seed's world is refused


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


@dataclass(frozen=True)
class _Area:
    """A region of the table top to draw positions in: an x and a y range, cut to an annulus of
    horizontal distances from the robot base (at the origin)."""

    x: tuple[float, float]
    y: tuple[float, float]
    reach: tuple[float, float]

    def draw(self, rng: np.random.Generator) -> tuple[float, float]:
        """A position drawn uniformly in the x-y box (it may fall outside the annulus)."""
        return float(rng.uniform(*self.x)), float(rng.uniform(*self.y))

    def holds(self, xy: tuple[float, float]) -> bool:
        """Whether `xy` lies within the annulus."""
        return self.reach[0] <= math.hypot(*xy) <= self.reach[1]


def parse_area(value: Any, where: Where, table: TableSpec, margin: float, reach: tuple[float, float]) -> _Area:
    """An ``area``: x and y ranges whose box keeps an object of half-extent `margin` on the table, and a
    ``reach`` range of distances from the base within `reach` (default: all of it)."""
    data = expect_mapping(value, where, AREA_KEYS, required=("x", "y"))
    x, y = expect_range(data["x"], where.at("x")), expect_range(data["y"], where.at("y"))
    half = np.array(table.size[:2]) / 2
    for key, (lo, hi), c, h in (("x", x, table.center_xy[0], half[0]), ("y", y, table.center_xy[1], half[1])):
        if lo < c - h + margin - TOUCH_TOL or hi > c + h - margin + TOUCH_TOL:
            where.at(key).fail(f"{lo:g}..{hi:g} reaches off the table (an object's centre must stay within "
                               f"{c - h + margin:.4g}..{c + h - margin:.4g}: the table less {margin:.4g} m)")
    r = get_field(data, "reach", where, expect_range, reach)
    if r[0] < reach[0] - TOUCH_TOL or r[1] > reach[1] + TOUCH_TOL:
        where.at("reach").fail(f"{r[0]:g}..{r[1]:g} m is not within {reach[0]:g}..{reach[1]:g} m")
    corners = [math.hypot(cx, cy) for cx in x for cy in y]
    nearest = math.hypot(min(max(0.0, x[0]), x[1]), min(max(0.0, y[0]), y[1]))
    if nearest > r[1] or max(corners) < r[0]:
        where.fail(f"the x-y box lies wholly outside the reach {r[0]:g}..{r[1]:g} m from the base")
    return _Area(x, y, r)


def expect_count(value: Any, where: Where, minimum: int, maximum: int) -> tuple[int, int]:
    """A count: a whole number, or an inclusive range [lo, hi] to draw it from uniformly."""
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            where.fail(f"expected a whole number or a range [lo, hi], got {describe(value)}")
        lo = expect_int(value[0], where.at(0), minimum=minimum, maximum=maximum)
        hi = expect_int(value[1], where.at(1), minimum=minimum, maximum=maximum)
        if lo > hi:
            where.fail(f"lower bound {lo} is above upper bound {hi}")
        return lo, hi
    n = expect_int(value, where, minimum=minimum, maximum=maximum)
    return n, n


def draw_count(count: tuple[int, int], rng: np.random.Generator) -> int:
    """A number drawn uniformly from the inclusive range."""
    return count[0] if count[0] == count[1] else int(rng.integers(count[0], count[1] + 1))


def choose_colors(colors: list[tuple[str, RGBA]], held_out: list[tuple[str, RGBA]], count: tuple[int, int] | None,
                  split: str, rng: np.random.Generator) -> list[tuple[str, RGBA]]:
    """The colours of one world, in palette order: all of `colors` without a count (no draw, as in the
    fixed-colour files); else `count` of them, training colours only in the train split, and at least
    one held-out colour in the test split (the rest from the whole palette)."""
    if count is None and not (split == "test" and held_out):
        return list(colors)
    n = len(colors) if count is None else draw_count(count, rng)
    if split == "test" and held_out:
        palette = colors + held_out
        first = len(colors) + int(rng.integers(len(held_out)))
        rest = [i for i in range(len(palette)) if i != first]
        picks = [first] + [rest[int(i)] for i in rng.choice(len(rest), size=n - 1, replace=False)]
        return [palette[i] for i in sorted(picks)]
    return [colors[int(i)] for i in sorted(rng.choice(len(colors), size=n, replace=False))]


def sample_blocks(value: Any, where: Where, table: TableSpec, rng: np.random.Generator, split: str,
                  seed: int) -> tuple[list[_Placed], tuple[str, ...]]:
    """A block distribution (the mapping form of ``blocks``), sampled; also the names of every colour
    it can draw (the problem's block pool, its vocabulary)."""
    if "spots" not in value and "area" not in value:
        where.at("spots").fail("missing required key (or 'area', for continuous positions)")
    if "spots" in value and "area" in value:
        where.fail("give either 'spots' (a grid or list of spots) or 'area' (continuous positions), not both")
    in_area = "area" in value
    data = expect_mapping(value, where, BLOCK_AREA_KEYS if in_area else BLOCK_SPOT_KEYS, required=("colors",))
    size = get_field(data, "size", where, number(positive=True), DEFAULT_BLOCK_SIZE)
    colors = parse_block_colors(data["colors"], where.at("colors"))
    held_out = get_field(data, "held_out_colors", where, parse_block_colors, [])
    names = [name for name, _ in colors]
    for i, (name, _) in enumerate(held_out):
        if name in names:
            where.at("held_out_colors").at(i).fail(f"colour {name!r} is also a training colour ('colors')")
    count = get_field(data, "count", where, lambda v, w: expect_count(v, w, 1, len(colors)), None)
    if count is not None and split == "test" and held_out and count[0] < 1:
        where.at("count").fail("a held-out world needs at least one block")
    yaw_range = get_field(data, "yaw_range", where, expect_range, (0.0, 0.0))
    chosen = choose_colors(colors, held_out, count, split, rng)
    pool = tuple(names + [name for name, _ in held_out])
    z = table.top_z + size / 2
    if in_area:
        diagonal = size * math.sqrt(2.0)
        spacing = get_field(data, "min_spacing", where, number(positive=True), diagonal)
        if spacing < diagonal - TOUCH_TOL:
            where.at("min_spacing").fail(f"{spacing:g} m is below the block's diagonal ({diagonal:.4g} m): "
                                         "blocks could overlap")
        area = parse_area(data["area"], where.at("area"), table, diagonal / 2, REACH_M)
        return scatter_blocks(chosen, size, z, area, spacing, yaw_range, rng, where, seed), pool
    spread = _Spread(expect_spots(data["spots"], where.at("spots")),
                     get_field(data, "jitter_xy", where, number(minimum=0.0), 0.0), yaw_range)
    most = len(colors) if count is None else count[1]
    if len(spread.spots) < most:
        where.at("spots").fail(f"{len(spread.spots)} spots for {most} blocks; need at least one spot per block")
    spots = rng.choice(len(spread.spots), size=len(chosen), replace=False)
    blocks = []
    for (name, color), spot in zip(chosen, spots):
        xy, yaw = _jitter(spread, int(spot), rng)
        blocks.append(_Placed(BlockSpec(name, color, size, (xy[0], xy[1], z), yaw), where.named(name), True))
    return blocks, pool


def scatter_blocks(chosen: list[tuple[str, RGBA]], size: float, z: float, area: _Area, spacing: float,
                   yaw_range: tuple[float, float], rng: np.random.Generator, where: Where, seed: int) -> list[_Placed]:
    """Blocks at positions drawn uniformly in `area`, each redrawn (rejection sampling) until its
    centre is at least `spacing` from every block placed before it; yaws from the range."""
    blocks: list[_Placed] = []
    for name, color in chosen:
        for _ in range(MAX_TRIES):
            xy = area.draw(rng)
            if area.holds(xy) and all(math.dist(xy, b.spec.position[:2]) >= spacing for b in blocks):
                break
        else:
            where.at("area").fail(f"could not place block {name!r} {spacing:g} m from the {len(blocks)} placed "
                                  f"before it in {MAX_TRIES} draws (the area is too small for {len(chosen)} "
                                  f"blocks); sampled with seed {seed}")
        yaw = float(rng.uniform(*yaw_range))
        blocks.append(_Placed(BlockSpec(name, color, size, (xy[0], xy[1], z), yaw), where.named(name), True))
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


def parse_blocks(value: Any, where: Where, table: TableSpec, rng: np.random.Generator, split: str = "train",
                 seed: int = 0) -> tuple[list[_Placed], tuple[str, ...]]:
    """The ``blocks`` section, either form, and the block pool (every name a world of the file may
    have); block names must be unique."""
    if isinstance(value, (list, tuple)):
        blocks = parse_explicit_blocks(list(value), where, table)
        pool = tuple(b.spec.name for b in blocks)
    elif isinstance(value, dict):
        blocks, pool = sample_blocks(value, where, table, rng, split, seed)
    else:
        where.fail(f"expected a list of blocks or a block distribution (a mapping), got {describe(value)}")
    seen: set[str] = set()
    for i, block in enumerate(blocks):
        if block.spec.name in seen:
            where.at(i).at("name").fail(f"block name {block.spec.name!r} is used twice")
        seen.add(block.spec.name)
    return blocks, pool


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


def parse_obstacles(value: Any, where: Where, table: TableSpec, rng: np.random.Generator,
                    blocks: Sequence[_Placed], seed: int = 0) -> list[_Placed]:
    """The ``obstacles``: a list (each explicit or on spots) or a distribution of a number of them
    (a mapping); names unique and distinct from block names."""
    if isinstance(value, dict):
        if "count" not in value:
            where.fail(f"expected a list of obstacles, or an obstacle distribution (a mapping with 'count'), "
                       f"got {describe(value)}")
        obstacles = sample_obstacle_set(value, where, table, rng, blocks, seed)
        items = list(range(len(obstacles)))
    else:
        items = expect_list(value, where, "a list of obstacles, or an obstacle distribution (a mapping)")
        _at_most(items, MAX_OBSTACLES, "obstacles", where)
        obstacles = [parse_obstacle(item, where.at(i), i, table, rng) for i, item in enumerate(items)]
    seen, names = set(), {b.spec.name for b in blocks}
    for i, obstacle in enumerate(obstacles):
        name = obstacle.spec.name
        if name in names:
            where.at(i).at("name").fail(f"obstacle name {name!r} is also a block name")
        if name in seen:
            where.at(i).at("name").fail(f"obstacle name {name!r} is used twice")
        seen.add(name)
    return obstacles


def sample_obstacle_set(value: dict, where: Where, table: TableSpec, rng: np.random.Generator,
                        blocks: Sequence[_Placed], seed: int) -> list[_Placed]:
    """An obstacle distribution: a drawn number of boxes, each of a size drawn between ``size_min``
    and ``size_max``, at a position in ``area`` and a yaw from ``yaw_range``, redrawn (rejection
    sampling) until its footprint is at least ``clearance`` from every block and earlier obstacle (and
    clear of the robot's base)."""
    data = expect_mapping(value, where, OBSTACLE_SET_KEYS, required=("count", "size_min", "size_max", "area"))
    count = expect_count(data["count"], where.at("count"), 0, MAX_OBSTACLES)
    lo = expect_vec(data["size_min"], where.at("size_min"), 3, positive=True)
    hi = expect_vec(data["size_max"], where.at("size_max"), 3, positive=True)
    for i, (a, b) in enumerate(zip(lo, hi)):
        if a > b:
            where.at("size_max").at(i).fail(f"{b:g} is below size_min's {a:g}")
    area = parse_area(data["area"], where.at("area"), table, math.hypot(hi[0], hi[1]) / 2, (0.0, math.inf))
    clearance = get_field(data, "clearance", where, number(minimum=0.0), 0.0)
    yaw_range = get_field(data, "yaw_range", where, expect_range, (0.0, 0.0))
    color = get_field(data, "color", where, expect_color, ObstacleSpec.color)
    prefix = get_field(data, "name", where, expect_str, "obstacle")
    shapes = [(b.spec, footprint(b.spec)) for b in blocks]
    obstacles: list[_Placed] = []
    for i in range(draw_count(count, rng)):
        name = prefix if i == 0 else f"{prefix}_{i}"
        size = tuple(float(v) for v in rng.uniform(lo, hi))
        for _ in range(MAX_TRIES):
            xy = area.draw(rng)
            spec = ObstacleSpec(name, size, (xy[0], xy[1], table.top_z + size[2] / 2), float(rng.uniform(*yaw_range)),
                                color)
            corners = footprint(spec)
            if (area.holds(xy) and footprint_distance(spec) >= BASE_RADIUS_M
                    and all(footprint_gap(corners, c) >= clearance for _, c in shapes)):
                break
        else:
            where.at("area").fail(f"could not place obstacle {name!r} {clearance:g} m clear of the blocks and "
                                  f"earlier obstacles in {MAX_TRIES} draws; sampled with seed {seed}")
        shapes.append((spec, corners))
        obstacles.append(_Placed(spec, where.named(name), True))
    return obstacles


def parse_goal(value: Any, where: Where, block_names: Sequence[str], rng: np.random.Generator | None = None,
               seed: int = 0, nested: bool = False) -> GoalSpec:
    """The ``goal`` section: ``on`` pairs, a ``tower`` (bottom to top), and/or ``any_stack``; or drawn
    with the seed: ``random_on`` (that many disjoint pairs of random blocks), ``random_tower`` (a tower
    of that many random blocks), ``one_of`` (one of a list of goals, chosen uniformly)."""
    data = expect_mapping(value, where, GOAL_KEYS if not nested else tuple(k for k in GOAL_KEYS if k != "one_of"))
    if not data:
        where.fail(f"expected one of {', '.join(GOAL_KEYS)}")
    rng = rng if rng is not None else np.random.default_rng(seed)
    if "one_of" in data:
        if len(data) > 1:
            where.at("one_of").fail("'one_of' cannot be combined with other goal keys")
        items = expect_list(data["one_of"], where.at("one_of"), "a list of goals", 1)
        chosen = int(rng.integers(len(items)))
        for i, item in enumerate(items):  # every alternative is checked, whichever the seed draws
            if i != chosen:
                parse_goal(item, where.at("one_of").at(i), block_names, np.random.default_rng(0), seed, nested=True)
        return parse_goal(items[chosen], where.at("one_of").at(chosen), block_names, rng, seed, nested=True)
    for key in ("tower", "random_tower"):
        others = [k for k in data if k != key]
        if key in data and others:
            with_ = ("'on' or 'any_stack'" if set(others) <= {"on", "any_stack"} else ", ".join(map(repr, others)))
            where.at(key).fail(f"{key!r} cannot be combined with {with_}")
    if "on" in data and "random_on" in data:
        where.at("random_on").fail("'random_on' cannot be combined with 'on'")
    pairs: list[tuple[tuple[str, str], Where]] = []
    if "on" in data:
        pairs = _goal_on_pairs(data["on"], where.at("on"), block_names)
    if "tower" in data:
        pairs = _goal_tower_pairs(data["tower"], where.at("tower"), block_names)
    if "random_on" in data:
        n = expect_int(data["random_on"], where.at("random_on"), minimum=1)
        names = _random_blocks(2 * n, where.at("random_on"), block_names, rng, seed)
        pairs = [((names[2 * i], names[2 * i + 1]), where.at("random_on")) for i in range(n)]
    if "random_tower" in data:
        h = expect_int(data["random_tower"], where.at("random_tower"), minimum=2)
        names = _random_blocks(h, where.at("random_tower"), block_names, rng, seed)
        pairs = [((names[i + 1], names[i]), where.at("random_tower")) for i in range(h - 1)]
    _check_goal_pairs(pairs)
    any_stack = None
    if "any_stack" in data:
        any_stack = expect_int(data["any_stack"], where.at("any_stack"), minimum=2)
        if any_stack > len(block_names):
            where.at("any_stack").fail(
                f"a tower of {any_stack} needs more blocks than the {len(block_names)} there are"
            )
    return GoalSpec(on=tuple(pair for pair, _ in pairs), any_stack=any_stack)


def _random_blocks(n: int, where: Where, block_names: Sequence[str], rng: np.random.Generator, seed: int) -> list[str]:
    """`n` distinct blocks drawn with the seed, in draw order."""
    if n > len(block_names):
        where.fail(f"needs {n} blocks but the world has {len(block_names)}; sampled with seed {seed}")
    return [block_names[int(i)] for i in rng.choice(len(block_names), size=n, replace=False)]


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


def parse_stack(data: dict, source: str, seed: int, split: str = "train") -> Problem:
    """The stacking domain's schema (a top-level mapping already checked by problem_from_dict).

    `split` "train" (the default) never draws a block distribution's ``held_out_colors``; "test" puts
    at least one of them in every world. A file without held-out colours gives the same world in both."""
    root = Where(str(source))
    if split not in SPLITS:
        root.at("split").fail(f"unknown split {split!r} (choose from {', '.join(SPLITS)})")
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
    blocks, pool = parse_blocks(data["blocks"], root.at("blocks"), table, rng, split, int(seed))
    names = [b.spec.name for b in blocks]
    goal = parse_goal(data["goal"], root.at("goal"), names, rng, int(seed))
    obstacles = get_field(data, "obstacles", root, lambda v, w: parse_obstacles(v, w, table, rng, blocks, int(seed)),
                          [])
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
        block_pool=pool if pool != tuple(names) else (),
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
