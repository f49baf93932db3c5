"""Load a problem file (YAML), validate it strictly, and sample a concrete scene.

A problem file describes a table, a camera, the robot's start, blocks, obstacles and a goal.
Blocks and obstacles are either given explicitly or as a distribution (spots to choose from,
jitter, yaw range); distributions are sampled with ``numpy.random.default_rng(seed)``, so the
same file and seed always give the same `Problem`. See ``problems/stack_obstacle.yaml`` for a
commented example of the schema.

Every mistake in a file raises `ProblemError`, whose text is one line
``"<path>: <field>: <message>"``, where field is a dotted/indexed path such as
``blocks[2].position`` or ``goal.on[0]`` (``-`` when the error concerns the whole file).
"""
from __future__ import annotations

import itertools
import math
import os
import re
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple, NoReturn

import numpy as np
import yaml

from tamp.types import RGBA, BlockSpec, CameraSpec, GoalSpec, ObstacleSpec, Problem, TableSpec, Vec3

__all__ = ["PALETTE", "ProblemError", "load_problem", "problem_from_dict"]

PALETTE: dict[str, RGBA] = {
    "red": (0.85, 0.12, 0.12, 1.0),
    "green": (0.15, 0.70, 0.20, 1.0),
    "blue": (0.15, 0.30, 0.85, 1.0),
    "yellow": (0.95, 0.85, 0.10, 1.0),
    "orange": (1.00, 0.55, 0.10, 1.0),
    "purple": (0.55, 0.25, 0.75, 1.0),
    "cyan": (0.10, 0.80, 0.85, 1.0),
    "magenta": (0.90, 0.20, 0.70, 1.0),
    "white": (0.95, 0.95, 0.95, 1.0),
    "black": (0.08, 0.08, 0.08, 1.0),
    "grey": (0.50, 0.50, 0.50, 1.0),
    "gray": (0.50, 0.50, 0.50, 1.0),
}

REACH_M = (0.25, 0.80)  # horizontal distance from the UR5 base (at the origin) it can work at
GRIPPER_MAX_M = 0.085  # the gripper fully open, metres
NUM_JOINTS = 6
DEFAULT_BLOCK_SIZE = 0.05
DEFAULT_TIME_LIMIT_S = 30.0
TOUCH_TOL = 1e-9  # footprints closer than this to touching count as touching, not overlapping

TOP_KEYS = ("name", "domain", "time_limit_s", "table", "camera", "robot", "blocks", "obstacles", "goal")
TABLE_KEYS = ("size", "center_xy", "top_z", "color")
CAMERA_KEYS = ("target", "distance", "pitch_deg", "yaw_deg", "fov_y_deg", "width", "height")
ROBOT_KEYS = ("start_q", "start_q_jitter", "start_gripper")
BLOCK_DIST_KEYS = ("size", "colors", "spots", "jitter_xy", "yaw_range")
BLOCK_KEYS = ("name", "color", "size", "position", "yaw")
OBSTACLE_KEYS = ("name", "size", "position", "yaw", "color")
OBSTACLE_DIST_KEYS = ("name", "size", "spots", "jitter_xy", "yaw_range", "color")
GOAL_KEYS = ("on", "tower", "any_stack")
SPOT_GRID_KEYS = ("x", "y")


class ProblemError(ValueError):
    """A problem file is wrong; ``str(err)`` is the one line ``"<path>: <field>: <message>"``."""

    def __init__(self, path: str | os.PathLike, field: str, message: str) -> None:
        """An error about `field` (``-`` or empty: the whole file) of the file at `path`."""
        self.path = _one_line(str(path))
        self.field = _one_line(field) or "-"
        self.message = _one_line(message)
        super().__init__(f"{self.path}: {self.field}: {self.message}")

    def __reduce__(self) -> tuple[type, tuple[str, str, str]]:
        """Pickle by the three attributes (the constructor does not take the formatted text)."""
        return (type(self), (self.path, self.field, self.message))


def _one_line(text: str) -> str:
    """`text` with line breaks turned into spaces."""
    return " ".join(text.splitlines())


# --------------------------------------------------------------------------------------------
# Reading YAML


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # libyaml when there is one
    """SafeLoader with YAML 1.2 booleans and floats, rejecting duplicate keys.

    Plain YAML 1.1 reads the goal key ``on:`` as the boolean true and ``1e-3`` as a string.
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        """Build a mapping, failing on a key that appears twice."""
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
            except TypeError:  # unhashable key; the constructor reports it
                continue
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep)


_BOOL_TAG = "tag:yaml.org,2002:bool"
_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != _BOOL_TAG]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(_BOOL_TAG, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _read_yaml(path: str | os.PathLike) -> Any:
    """The parsed contents of the YAML file at `path`."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ProblemError(path, "-", "no such file") from None
    except IsADirectoryError:
        raise ProblemError(path, "-", "is a directory, not a file") from None
    except UnicodeDecodeError:
        raise ProblemError(path, "-", "not UTF-8 text") from None
    except OSError as err:
        raise ProblemError(path, "-", f"cannot read file: {err.strerror or err}") from None
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ProblemError(path, "-", f"invalid YAML{where}: {err.problem or err.context}") from None
    except yaml.YAMLError as err:
        raise ProblemError(path, "-", f"invalid YAML: {err}") from None


# --------------------------------------------------------------------------------------------
# Typed field checking


@dataclass(frozen=True)
class Where:
    """The place of a value: the file it came from and its field path inside it."""

    source: str
    field: str = ""

    def at(self, key: str | int) -> Where:
        """The place of mapping key `key` (a name) or list index `key` (an int) below this one."""
        if isinstance(key, int):
            return Where(self.source, f"{self.field}[{key}]")
        return Where(self.source, f"{self.field}.{key}" if self.field else key)

    def named(self, name: str) -> Where:
        """The place of the list item called `name`, e.g. ``blocks[red]``."""
        return Where(self.source, f"{self.field}[{name}]")

    def fail(self, message: str) -> NoReturn:
        """Raise a ProblemError about the value here."""
        raise ProblemError(self.source, self.field, message)


def describe(value: Any, limit: int = 60) -> str:
    """A short YAML-flavoured rendering of `value` for error messages."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif value is None:
        text = "null"
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(describe(v, limit) for v in value) + "]"
    elif isinstance(value, dict):
        text = "a mapping {" + ", ".join(f"{describe(k)}: ..." for k in value) + "}"
    elif isinstance(value, (str, int, float)):
        text = repr(value)
    else:
        text = f"a {type(value).__name__}"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _is_number(value: Any) -> bool:
    """Whether `value` is an int or float (a bool is not a number)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def expect_mapping(
    value: Any, where: Where, allowed: Collection[str], required: Collection[str] = ()
) -> dict[str, Any]:
    """`value` as a mapping with string keys, all in `allowed`, including every `required` one."""
    if not isinstance(value, dict):
        where.fail(f"expected a mapping, got {describe(value)}")
    for key in value:
        if not isinstance(key, str):
            where.fail(f"keys must be names, got {describe(key)}")
        if key not in allowed:
            where.at(key).fail(f"unknown key {key!r} (allowed: {', '.join(allowed)})")
    for key in required:
        if key not in value:
            where.at(key).fail("missing required key")
    return value


def expect_list(value: Any, where: Where, what: str = "a list", min_len: int = 0) -> list[Any]:
    """`value` as a list (a tuple is accepted too) of at least `min_len` items."""
    if not isinstance(value, (list, tuple)):
        where.fail(f"expected {what}, got {describe(value)}")
    if len(value) < min_len:
        need = "not empty" if min_len == 1 else f"at least {min_len} items"
        where.fail(f"expected {what} ({need}), got {describe(value)}")
    return list(value)


def expect_str(value: Any, where: Where) -> str:
    """`value` as a non-empty string."""
    if not isinstance(value, str):
        where.fail(f"expected a name (a string), got {describe(value)}")
    if not value.strip():
        where.fail("expected a non-empty name")
    return value


def expect_number(
    value: Any,
    where: Where,
    *,
    positive: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
) -> float:
    """`value` as a finite float, optionally > 0 and within [minimum, maximum]."""
    if not _is_number(value):
        where.fail(f"expected a number, got {describe(value)}")
    number = float(value)
    if not math.isfinite(number):
        where.fail(f"expected a finite number, got {describe(value)}")
    if positive and number <= 0:
        where.fail(f"expected a positive number, got {describe(value)}")
    if minimum is not None and number < minimum:
        where.fail(f"expected a number >= {minimum:g}, got {describe(value)}")
    if maximum is not None and number > maximum:
        where.fail(f"expected a number <= {maximum:g}, got {describe(value)}")
    return number


def expect_int(value: Any, where: Where, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """`value` as an int (not a bool, not a float) within [minimum, maximum]."""
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
        where.fail(f"expected a whole number, got {describe(value)}")
    number = int(value)
    if minimum is not None and number < minimum:
        where.fail(f"expected a whole number >= {minimum}, got {number}")
    if maximum is not None and number > maximum:
        where.fail(f"expected a whole number <= {maximum}, got {number}")
    return number


def expect_vec(value: Any, where: Where, n: int | Sequence[int], *, positive: bool = False) -> tuple[float, ...]:
    """`value` as a tuple of `n` finite floats (`n` may list several allowed lengths)."""
    lengths = (n,) if isinstance(n, int) else tuple(n)
    what = "a list of " + " or ".join(str(k) for k in lengths) + " numbers"
    if not isinstance(value, (list, tuple)) or len(value) not in lengths:
        where.fail(f"expected {what}, got {describe(value)}")
    return tuple(expect_number(v, where.at(i), positive=positive) for i, v in enumerate(value))


def expect_range(value: Any, where: Where) -> tuple[float, float]:
    """`value` as an interval [lo, hi] with lo <= hi."""
    lo, hi = expect_vec(value, where, 2)
    if lo > hi:
        where.fail(f"lower bound {lo:g} is above upper bound {hi:g}")
    return lo, hi


def expect_color(value: Any, where: Where, default_name: str | None = None) -> RGBA:
    """`value` as RGBA: a palette name, [r, g, b] or [r, g, b, a] in [0, 1]; null means the
    palette colour called `default_name`."""
    if value is None and default_name is not None:
        value = default_name
        if value not in PALETTE:
            where.fail(f"no colour given and {value!r} is not a palette colour ({', '.join(PALETTE)})")
    if isinstance(value, str):
        if value not in PALETTE:
            where.fail(f"unknown colour {value!r} (palette: {', '.join(PALETTE)})")
        return PALETTE[value]
    if not isinstance(value, (list, tuple)) or len(value) not in (3, 4):
        where.fail(f"expected a palette name or a list of 3 or 4 numbers (RGB or RGBA), got {describe(value)}")
    rgba = [expect_number(v, where.at(i), minimum=0.0, maximum=1.0) for i, v in enumerate(value)]
    return (rgba[0], rgba[1], rgba[2], rgba[3] if len(rgba) == 4 else 1.0)


def expect_spots(value: Any, where: Where) -> tuple[tuple[float, float], ...]:
    """Candidate (x, y) spots: a list of [x, y] pairs or a grid mapping {x: [...], y: [...]}."""
    if isinstance(value, dict):
        grid = expect_mapping(value, where, SPOT_GRID_KEYS, required=SPOT_GRID_KEYS)
        axes = []
        for key in SPOT_GRID_KEYS:
            values = expect_list(grid[key], where.at(key), "a list of numbers", 1)
            axes.append([expect_number(v, where.at(key).at(i)) for i, v in enumerate(values)])
        spots = tuple(itertools.product(*axes))
    else:
        items = expect_list(value, where, "a list of [x, y] spots or a mapping {x: [...], y: [...]}", 1)
        spots = tuple(expect_vec(item, where.at(i), 2) for i, item in enumerate(items))
    for i, spot in enumerate(spots):
        if spot in spots[:i]:
            where.fail(f"spot {describe(list(spot))} is listed twice")
    return spots


Checker = Callable[[Any, Where], Any]


def number(**bounds: Any) -> Checker:
    """A checker of numbers with the given `expect_number` bounds."""
    return lambda value, where: expect_number(value, where, **bounds)


def vec(n: int | Sequence[int], **bounds: Any) -> Checker:
    """A checker of lists of `n` numbers."""
    return lambda value, where: expect_vec(value, where, n, **bounds)


def _get(data: dict[str, Any], key: str, where: Where, check: Checker, default: Any) -> Any:
    """`check(data[key])` at the key's place, or `default` when the key is absent."""
    return check(data[key], where.at(key)) if key in data else default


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
        size=_get(data, "size", where, vec(3, positive=True), base.size),
        center_xy=_get(data, "center_xy", where, vec(2), base.center_xy),
        top_z=_get(data, "top_z", where, expect_number, base.top_z),
        color=_get(data, "color", where, expect_color, base.color),
    )


def parse_camera(value: Any, where: Where, base: CameraSpec | None = None) -> CameraSpec:
    """The ``camera`` section (angles in degrees in the file, radians in the result); absent keys
    take `base`'s values (default: the stacking task's camera)."""
    data = expect_mapping(value, where, CAMERA_KEYS)
    base = base or CameraSpec()

    def degrees(key: str, default: float, **bounds: float) -> float:
        """The angle at `key`, converted to radians."""
        if key not in data:
            return default
        return math.radians(expect_number(data[key], where.at(key), **bounds))

    fov = degrees("fov_y_deg", base.fov_y, positive=True)
    if fov >= math.pi:
        where.at("fov_y_deg").fail(f"expected a field of view below 180 degrees, got {data['fov_y_deg']!r}")
    return CameraSpec(
        target=_get(data, "target", where, vec(3), base.target),
        distance=_get(data, "distance", where, number(positive=True), base.distance),
        pitch=degrees("pitch_deg", base.pitch),
        yaw=degrees("yaw_deg", base.yaw),
        fov_y=fov,
        width=_get(data, "width", where, lambda v, w: expect_int(v, w, minimum=1), base.width),
        height=_get(data, "height", where, lambda v, w: expect_int(v, w, minimum=1), base.height),
    )


def parse_robot(value: Any, where: Where) -> _Robot:
    """The ``robot`` section."""
    data = expect_mapping(value, where, ROBOT_KEYS, required=("start_q",))
    return _Robot(
        start_q=expect_vec(data["start_q"], where.at("start_q"), NUM_JOINTS),
        jitter=_get(data, "start_q_jitter", where, number(minimum=0.0), 0.0),
        gripper=_get(data, "start_gripper", where, number(minimum=0.0, maximum=GRIPPER_MAX_M), GRIPPER_MAX_M),
    )


def parse_spread(data: dict[str, Any], where: Where) -> _Spread:
    """The ``spots``, ``jitter_xy`` and ``yaw_range`` keys of a sampled block set or obstacle."""
    return _Spread(
        spots=expect_spots(data["spots"], where.at("spots")),
        jitter_xy=_get(data, "jitter_xy", where, number(minimum=0.0), 0.0),
        yaw_range=_get(data, "yaw_range", where, expect_range, (0.0, 0.0)),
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
        names = [expect_str(name, where) for name in value]
        return [(name, expect_color(value[name], where.at(name), default_name=name)) for name in names]
    names = expect_list(value, where, "a mapping of colour names to colours, or a list of palette names", 1)
    result = []
    for i, name in enumerate(names):
        result.append((expect_str(name, where.at(i)), expect_color(name, where.at(i))))
        if name in names[:i]:
            where.at(i).fail(f"colour {name!r} is listed twice")
    return result


def sample_blocks(value: Any, where: Where, table: TableSpec, rng: np.random.Generator) -> list[_Placed]:
    """A block distribution (the mapping form of ``blocks``), sampled."""
    data = expect_mapping(value, where, BLOCK_DIST_KEYS, required=("colors", "spots"))
    size = _get(data, "size", where, number(positive=True), DEFAULT_BLOCK_SIZE)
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
    blocks = []
    for i, item in enumerate(value):
        w = where.at(i)
        data = expect_mapping(item, w, BLOCK_KEYS, required=("name", "position"))
        name = expect_str(data["name"], w.at("name"))
        color = expect_color(data.get("color"), w.at("color"), default_name=name)
        size = _get(data, "size", w, number(positive=True), DEFAULT_BLOCK_SIZE)
        position = parse_position(data["position"], w.at("position"), table.top_z + size / 2)
        yaw = _get(data, "yaw", w, expect_number, 0.0)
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
    for i, block in enumerate(blocks):
        if any(b.spec.name == block.spec.name for b in blocks[:i]):
            where.at(i).at("name").fail(f"block name {block.spec.name!r} is used twice")
    return blocks


def parse_obstacle(item: Any, where: Where, index: int, table: TableSpec, rng: np.random.Generator) -> _Placed:
    """One item of ``obstacles``, explicit (with ``position``) or sampled (with ``spots``)."""
    sampled = isinstance(item, dict) and "spots" in item
    data = expect_mapping(item, where, OBSTACLE_DIST_KEYS if sampled else OBSTACLE_KEYS, required=("size",))
    if not sampled and "position" not in data:
        where.fail("an obstacle needs either 'position' (explicit) or 'spots' (sampled)")
    name = _get(data, "name", where, expect_str, "obstacle" if index == 0 else f"obstacle_{index}")
    size = expect_vec(data["size"], where.at("size"), 3, positive=True)
    color = _get(data, "color", where, expect_color, ObstacleSpec.color)
    rest_z = table.top_z + size[2] / 2
    if sampled:
        spread = parse_spread(data, where)
        xy, yaw = _jitter(spread, int(rng.integers(len(spread.spots))), rng)
        return _Placed(ObstacleSpec(name, size, (xy[0], xy[1], rest_z), yaw, color), where, True)
    position = parse_position(data["position"], where.at("position"), rest_z)
    yaw = _get(data, "yaw", where, expect_number, 0.0)
    return _Placed(ObstacleSpec(name, size, position, yaw, color), where.at("position"), False)


def parse_obstacles(
    value: Any, where: Where, table: TableSpec, rng: np.random.Generator, block_names: Collection[str]
) -> list[_Placed]:
    """The ``obstacles`` list; names unique and distinct from block names."""
    obstacles = []
    for i, item in enumerate(expect_list(value, where, "a list of obstacles")):
        obstacle = parse_obstacle(item, where.at(i), i, table, rng)
        name = obstacle.spec.name
        if name in block_names:
            where.at(i).at("name").fail(f"obstacle name {name!r} is also a block name")
        if any(o.spec.name == name for o in obstacles):
            where.at(i).at("name").fail(f"obstacle name {name!r} is used twice")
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


def footprint(spec: BlockSpec | ObstacleSpec) -> np.ndarray:
    """The four (x, y) corners of an object's footprint, as a 4x2 array."""
    sx, sy = (spec.size, spec.size) if isinstance(spec, BlockSpec) else spec.size[:2]
    c, s = math.cos(spec.yaw), math.sin(spec.yaw)
    local = np.array([[sx, sy], [-sx, sy], [-sx, -sy], [sx, -sy]]) / 2
    return local @ np.array([[c, s], [-s, c]]) + np.array(spec.position[:2])


def footprints_overlap(a: np.ndarray, b: np.ndarray, tol: float = TOUCH_TOL) -> bool:
    """Whether two convex footprints (corner arrays) overlap, by the separating-axis test.

    Footprints that only touch (within `tol`) do not overlap.
    """
    for corners in (a, b):
        edges = np.roll(corners, -1, axis=0) - corners
        for edge in edges:
            axis = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            pa, pb = a @ axis, b @ axis
            if pa.max() <= pb.min() + tol or pb.max() <= pa.min() + tol:
                return False
    return True


def _kind(spec: BlockSpec | ObstacleSpec) -> str:
    """'block' or 'obstacle'."""
    return "block" if isinstance(spec, BlockSpec) else "obstacle"


def check_scene(blocks: list[_Placed], obstacles: list[_Placed], table: TableSpec, seed: int) -> None:
    """Every object on the table, every block within reach and clear of the others."""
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
        height = spec.size if isinstance(spec, BlockSpec) else spec.size[2]
        if spec.position[2] - height / 2 < table.top_z - TOUCH_TOL:
            fail(placed, f"{_kind(spec)} {spec.name!r} reaches below the table top (z = {table.top_z:g})")
    for block in blocks:
        distance = math.hypot(*block.spec.position[:2])
        if not REACH_M[0] <= distance <= REACH_M[1]:
            fail(block, f"block {block.spec.name!r} is out of reach of the UR5 ({distance:.2f} m from the base; "
                 f"reachable {REACH_M[0]:.2f}-{REACH_M[1]:.2f} m)")
    for i, block in enumerate(blocks):
        for other in blocks[:i] + obstacles:
            if footprints_overlap(shapes[id(block)], shapes[id(other)]):
                fail(block, f"block {block.spec.name!r} overlaps {_kind(other.spec)} {other.spec.name!r} "
                     f"({other.where.field})", other)


# --------------------------------------------------------------------------------------------
# Entry points


def problem_from_dict(data: Any, source: str = "<dict>", seed: int = 0) -> Any:
    """Validate parsed problem data (as from a YAML file called `source`) and sample it with `seed`.

    The ``domain:`` key (default "stack") chooses the schema: each domain parses its own file
    (tamp.domains), with the helpers and the one-line errors of this module.
    """
    root = Where(str(source))
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, (bool, np.bool_)) or seed < 0:
        Where(str(source), "seed").fail(f"expected a whole number >= 0, got {describe(seed)}")
    if data is None:
        root.fail("the file is empty; expected a mapping at the top level")
    if not isinstance(data, dict):
        root.fail(f"expected a mapping at the top level, got {describe(data)}")
    from .domains import get_domain, known_domains

    name = _get(data, "domain", root, expect_str, "stack")
    if name not in known_domains():
        root.at("domain").fail(f"unknown domain {name!r} (known: {', '.join(known_domains())})")
    return get_domain(name).parse_problem(data, str(source), int(seed))


def stack_problem_from_dict(data: dict, source: str, seed: int) -> Problem:
    """The stacking domain's schema (a top-level mapping already checked by problem_from_dict)."""
    root = Where(str(source))
    expect_mapping(data, root, TOP_KEYS, required=("robot", "blocks", "goal"))
    default_name = "problem" if str(source).startswith("<") else Path(str(source)).stem
    name = _get(data, "name", root, expect_str, default_name)
    domain = _get(data, "domain", root, expect_str, "stack")
    time_limit = _get(data, "time_limit_s", root, number(positive=True), DEFAULT_TIME_LIMIT_S)
    table = _get(data, "table", root, parse_table, TableSpec())
    camera = _get(data, "camera", root, parse_camera, CameraSpec())
    robot = parse_robot(data["robot"], root.at("robot"))
    rng = np.random.default_rng(int(seed))
    blocks = parse_blocks(data["blocks"], root.at("blocks"), table, rng)
    names = [b.spec.name for b in blocks]
    goal = parse_goal(data["goal"], root.at("goal"), names)
    obstacles = _get(data, "obstacles", root, lambda v, w: parse_obstacles(v, w, table, rng, names), [])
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
        time_limit_s=time_limit,
        domain=domain,
        extras={"sampled": any(p.sampled for p in blocks + obstacles) or robot.jitter > 0},
    )


def load_problem(path: str | os.PathLike, seed: int = 0) -> Any:
    """Read, validate and sample the problem file at `path` (same `seed`, same Problem)."""
    return problem_from_dict(_read_yaml(path), source=os.fspath(path), seed=seed)
