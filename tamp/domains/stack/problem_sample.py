"""Drawing the stacking schema's blocks and obstacles with the seed: spots, areas, colours, counts."""
from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...schema import (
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
    number,
)
from .footprints import TOUCH_TOL, footprint, footprint_distance, footprint_gap
from ...types import RGBA
from .problem_parse import (AREA_KEYS, BLOCK_AREA_KEYS, BLOCK_SPOT_KEYS, DEFAULT_BLOCK_SIZE,
                            MAX_OBSTACLES, MAX_TRIES, OBSTACLE_DIST_KEYS,
                            OBSTACLE_KEYS, OBSTACLE_SET_KEYS, Placed, Spread, arm_or_default, at_most, base_xy,
                            parse_block_colors, parse_position, parse_spread)
from .types import BlockSpec, ObstacleSpec, TableSpec
from .problem_surfaces import parse_block_list, surface_under


@dataclass(frozen=True)
class _Area:
    """A region of the table top to draw positions in: an x and a y range, cut to an annulus of
    horizontal distances from the robot base (at `centre`)."""

    x: tuple[float, float]
    y: tuple[float, float]
    reach: tuple[float, float]
    centre: tuple[float, float] = (0.0, 0.0)

    def draw(self, rng: np.random.Generator) -> tuple[float, float]:
        """A position drawn uniformly in the x-y box (it may fall outside the annulus)."""
        return float(rng.uniform(*self.x)), float(rng.uniform(*self.y))

    def holds(self, xy: tuple[float, float]) -> bool:
        """Whether `xy` lies within the annulus."""
        return self.reach[0] <= math.hypot(xy[0] - self.centre[0], xy[1] - self.centre[1]) <= self.reach[1]


def parse_area(value: Any, where: Where, table: TableSpec, margin: float, reach: tuple[float, float],
               centre: tuple[float, float] = (0.0, 0.0)) -> _Area:
    """An ``area``: x and y ranges whose box keeps an object of half-extent `margin` on the table, and a
    ``reach`` range of distances from the base (at `centre`) within `reach` (default: all of it)."""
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
    bx, by = centre
    corners = [math.hypot(cx - bx, cy - by) for cx in x for cy in y]
    nearest = math.hypot(min(max(bx, x[0]), x[1]) - bx, min(max(by, y[0]), y[1]) - by)
    if nearest > r[1] or max(corners) < r[0]:
        where.fail(f"the x-y box lies wholly outside the reach {r[0]:g}..{r[1]:g} m from the base")
    return _Area(x, y, r, centre)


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
                  seed: int, arm=None) -> tuple[list[Placed], tuple[str, ...]]:
    """A block distribution (the mapping form of ``blocks``), sampled; also the names of every colour
    it can draw (the problem's block pool, its vocabulary). An ``area`` is cut to the reach band of `arm`
    ((robot description, X_world_base); None: the default arm at the origin) about its base."""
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
        arm = arm_or_default(arm)
        area = parse_area(data["area"], where.at("area"), table, diagonal / 2, arm[0].reach, base_xy(arm))
        return scatter_blocks(chosen, size, z, area, spacing, yaw_range, rng, where, seed), pool
    spread = Spread(expect_spots(data["spots"], where.at("spots")),
                    get_field(data, "jitter_xy", where, number(minimum=0.0), 0.0), yaw_range)
    most = len(colors) if count is None else count[1]
    if len(spread.spots) < most:
        where.at("spots").fail(f"{len(spread.spots)} spots for {most} blocks; need at least one spot per block")
    spots = rng.choice(len(spread.spots), size=len(chosen), replace=False)
    blocks = []
    for (name, color), spot in zip(chosen, spots):
        xy, yaw = _jitter(spread, int(spot), rng)
        blocks.append(Placed(BlockSpec(name, color, size, (xy[0], xy[1], z), yaw), where.named(name), True))
    return blocks, pool


def scatter_blocks(chosen: list[tuple[str, RGBA]], size: float, z: float, area: _Area, spacing: float,
                   yaw_range: tuple[float, float], rng: np.random.Generator, where: Where, seed: int) -> list[Placed]:
    """Blocks at positions drawn uniformly in `area`, each redrawn (rejection sampling) until its
    centre is at least `spacing` from every block placed before it; yaws from the range."""
    blocks: list[Placed] = []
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
        blocks.append(Placed(BlockSpec(name, color, size, (xy[0], xy[1], z), yaw), where.named(name), True))
    return blocks


def _jitter(spread: Spread, spot: int, rng: np.random.Generator) -> tuple[tuple[float, float], float]:
    """Spot number `spot` moved by up to the jitter on x and y, and a yaw from the range."""
    dx, dy = rng.uniform(-spread.jitter_xy, spread.jitter_xy, size=2)
    x, y = spread.spots[spot]
    return (float(x + dx), float(y + dy)), float(rng.uniform(*spread.yaw_range))


def parse_blocks(value: Any, where: Where, table: TableSpec, rng: np.random.Generator, split: str = "train",
                 seed: int = 0, supports=None, has_table: bool = True,
                 arm=None) -> tuple[list[Placed], tuple[str, ...]]:
    """The ``blocks`` section, either form, and the block pool (every name a world of the file may
    have); block names must be unique. `supports`: the file's surfaces (None without ``surfaces``); `arm`: the
    problem's (sample_blocks)."""
    if isinstance(value, (list, tuple)):
        blocks = parse_block_list(list(value), where, table, supports)
        pool = tuple(b.spec.name for b in blocks)
    elif isinstance(value, dict):
        if not has_table:
            where.fail("a block distribution is drawn on the table: with 'surfaces' and no 'table', list the blocks")
        blocks, pool = sample_blocks(value, where, table, rng, split, seed, arm)
    else:
        where.fail(f"expected a list of blocks or a block distribution (a mapping), got {describe(value)}")
    seen: set[str] = set()
    for i, block in enumerate(blocks):
        if block.spec.name in seen:
            where.at(i).at("name").fail(f"block name {block.spec.name!r} is used twice")
        seen.add(block.spec.name)
    return blocks, pool


def parse_obstacle(item: Any, where: Where, index: int, table: TableSpec, rng: np.random.Generator,
                   supports=None) -> Placed:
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
        return Placed(ObstacleSpec(name, size, (xy[0], xy[1], rest_z), yaw, color), where, True)
    if supports is not None:  # with surfaces: [x, y] rests on the surface under it
        xy = expect_vec(data["position"], where.at("position"), (2, 3))
        surface = surface_under(xy[:2], supports)
        if len(xy) == 2 and surface is None:
            where.at("position").fail(f"no surface under ({xy[0]:g}, {xy[1]:g})")
        rest_z = surface.top_z + size[2] / 2 if surface is not None else rest_z
    position = parse_position(data["position"], where.at("position"), rest_z)
    yaw = get_field(data, "yaw", where, expect_number, 0.0)
    return Placed(ObstacleSpec(name, size, position, yaw, color), where.at("position"), False)


def parse_obstacles(value: Any, where: Where, table: TableSpec, rng: np.random.Generator,
                    blocks: Sequence[Placed], seed: int = 0, supports=None, has_table: bool = True,
                    arm=None) -> list[Placed]:
    """The ``obstacles``: a list (each explicit or on spots) or a distribution of a number of them
    (a mapping); names unique and distinct from block names. `arm`: the problem's (sample_obstacle_set)."""
    if isinstance(value, dict):
        if "count" not in value:
            where.fail(f"expected a list of obstacles, or an obstacle distribution (a mapping with 'count'), "
                       f"got {describe(value)}")
        if not has_table:
            where.fail("an obstacle distribution is drawn on the table: with 'surfaces' and no 'table', list them")
        obstacles = sample_obstacle_set(value, where, table, rng, blocks, seed, arm)
        items = list(range(len(obstacles)))
    else:
        items = expect_list(value, where, "a list of obstacles, or an obstacle distribution (a mapping)")
        at_most(items, MAX_OBSTACLES, "obstacles", where)
        obstacles = [parse_obstacle(item, where.at(i), i, table, rng, supports) for i, item in enumerate(items)]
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
                        blocks: Sequence[Placed], seed: int, arm=None) -> list[Placed]:
    """An obstacle distribution: a drawn number of boxes, each of a size drawn between ``size_min``
    and ``size_max``, at a position in ``area`` and a yaw from ``yaw_range``, redrawn (rejection
    sampling) until its footprint is at least ``clearance`` from every block and earlier obstacle (and
    clear of the base of `arm`, (robot description, X_world_base); None: the default arm at the origin)."""
    data = expect_mapping(value, where, OBSTACLE_SET_KEYS, required=("count", "size_min", "size_max", "area"))
    count = expect_count(data["count"], where.at("count"), 0, MAX_OBSTACLES)
    lo = expect_vec(data["size_min"], where.at("size_min"), 3, positive=True)
    hi = expect_vec(data["size_max"], where.at("size_max"), 3, positive=True)
    for i, (a, b) in enumerate(zip(lo, hi)):
        if a > b:
            where.at("size_max").at(i).fail(f"{b:g} is below size_min's {a:g}")
    arm = arm_or_default(arm)
    base, base_radius = base_xy(arm), arm[0].base_radius
    area = parse_area(data["area"], where.at("area"), table, math.hypot(hi[0], hi[1]) / 2, (0.0, math.inf), base)
    clearance = get_field(data, "clearance", where, number(minimum=0.0), 0.0)
    yaw_range = get_field(data, "yaw_range", where, expect_range, (0.0, 0.0))
    color = get_field(data, "color", where, expect_color, ObstacleSpec.color)
    prefix = get_field(data, "name", where, expect_str, "obstacle")
    shapes = [(b.spec, footprint(b.spec)) for b in blocks]
    obstacles: list[Placed] = []
    for i in range(draw_count(count, rng)):
        name = prefix if i == 0 else f"{prefix}_{i}"
        size = tuple(float(v) for v in rng.uniform(lo, hi))
        for _ in range(MAX_TRIES):
            xy = area.draw(rng)
            spec = ObstacleSpec(name, size, (xy[0], xy[1], table.top_z + size[2] / 2), float(rng.uniform(*yaw_range)),
                                color)
            corners = footprint(spec)
            if (area.holds(xy) and footprint_distance(spec, base) >= base_radius
                    and all(footprint_gap(corners, c) >= clearance for _, c in shapes)):
                break
        else:
            where.at("area").fail(f"could not place obstacle {name!r} {clearance:g} m clear of the blocks and "
                                  f"earlier obstacles in {MAX_TRIES} draws; sampled with seed {seed}")
        shapes.append((spec, corners))
        obstacles.append(Placed(spec, where.named(name), True))
    return obstacles
