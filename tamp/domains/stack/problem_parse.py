"""The stacking schema's sections before sampling: keys and limits, the table, the robot, positions,
colours and counts."""
from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ...robot import DEFAULT_ARM, robot_description
from ...errors import ParameterError
from ...geometry import pose_matrix
from ...schema import (
    Where,
    expect_color,
    expect_list,
    expect_mapping,
    expect_number,
    expect_range,
    expect_spots,
    expect_str,
    expect_vec,
    get_field,
    number,
    vec,
)
from ...types import RGBA
from .types import BlockSpec, ObstacleSpec, TableSpec, Vec3


MAX_BLOCKS = 100  # blocks in a problem (the shipped ones have 3 or 4); every pair is checked
MAX_OBSTACLES = 100
DEFAULT_BLOCK_SIZE = 0.05
DEFAULT_EPISODE_TIME_LIMIT_S = 30.0  # s of executed motion an episode may take (the papers' time-out)

TOP_KEYS = ("name", "domain", "episode_time_limit_s", "table", "surfaces", "camera", "robot", "blocks", "obstacles",
            "goal")
SURFACE_KEYS = ("name", "size", "center_xy", "top_z", "yaw", "color")
TABLE_KEYS = ("size", "center_xy", "top_z", "color")
ROBOT_KEYS = ("model", "urdf", "base", "start_q", "start_q_jitter", "start_gripper")
URDF_KEYS = ("path", "base_link", "tcp_frame", "finger_joints", "finger_bodies", "home")
BLOCK_SPOT_KEYS = ("size", "colors", "held_out_colors", "count", "spots", "jitter_xy", "yaw_range")
BLOCK_AREA_KEYS = ("size", "colors", "held_out_colors", "count", "area", "min_spacing", "yaw_range")
BLOCK_KEYS = ("name", "color", "size", "position", "yaw")
BLOCK_ON_KEYS = ("name", "color", "size", "on", "position", "yaw")
OBSTACLE_KEYS = ("name", "size", "position", "yaw", "color")
OBSTACLE_DIST_KEYS = ("name", "size", "spots", "jitter_xy", "yaw_range", "color")
OBSTACLE_SET_KEYS = ("count", "name", "size_min", "size_max", "area", "clearance", "yaw_range", "color")
AREA_KEYS = ("x", "y", "reach")
GOAL_KEYS = ("on", "tower", "any_stack", "at_pose", "random_on", "random_tower", "one_of")
AT_POSE_KEYS = ("object", "position", "yaw")
MAX_TRIES = 2000  # rejection-sampling draws for one block or obstacle before the seed's world is refused



@dataclass(frozen=True)
class _Robot:
    """The robot section before sampling."""

    start_q: tuple[float, ...]
    jitter: float
    gripper: float
    model: str = DEFAULT_ARM  # the arm (tamp.robot.ARMS)
    base: tuple = tuple(map(tuple, np.eye(4)))  # X_WB, the base link's pose in the world


@dataclass(frozen=True)
class Spread:
    """Where a sampled object may go: candidate spots, jitter on x and y, and a yaw range."""

    spots: tuple[tuple[float, float], ...]
    jitter_xy: float
    yaw_range: tuple[float, float]


class Placed(NamedTuple):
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
    """The ``robot`` section: `model` (the arm, default ur5), `base` ([x, y, z, yaw], default the origin), `start_q`
    (one angle per joint; default the arm's home, where it has one), `start_q_jitter`, `start_gripper`."""
    data = expect_mapping(value, where, ROBOT_KEYS)
    if "urdf" in data and "model" in data:
        where.fail("give either 'model' (a shipped or registered arm) or 'urdf' (your own), not both")
    model = get_field(data, "model", where, expect_str, DEFAULT_ARM)
    if "urdf" in data:
        model = urdf_arm(data["urdf"], where.at("urdf"))
    try:
        arm = robot_description(model)
    except ParameterError as err:
        where.at("model").fail(err.message)
    if "start_q" in data:
        start_q = expect_vec(data["start_q"], where.at("start_q"), arm.dof)
    elif arm.home is not None:
        start_q = tuple(float(v) for v in arm.home)
    else:
        where.fail(f"missing required key 'start_q' ({arm.dof} joint angles of the {arm.name})")
    base = get_field(data, "base", where, vec(4), (0.0, 0.0, 0.0, 0.0))
    opening = arm.gripper.max_opening
    return _Robot(
        start_q=start_q,
        jitter=get_field(data, "start_q_jitter", where, number(minimum=0.0), 0.0),
        gripper=get_field(data, "start_gripper", where, number(minimum=0.0, maximum=opening), opening),
        model=model.lower(),
        base=tuple(tuple(float(v) for v in row) for row in pose_matrix(base[:3], base[3])),
    )


def urdf_arm(value: Any, where: Where) -> str:
    """A user's own arm, ``urdf: {path, base_link, tcp_frame, finger_joints, finger_bodies, home}`` (the path relative
    to the problem file), made known by the name it returns (``urdf:<resolved path>``; tamp.arm.urdf_arm)."""
    import os

    data = expect_mapping(value, where, URDF_KEYS, required=("path", "base_link", "tcp_frame"))
    base = os.path.dirname(where.source) if not where.source.startswith("<") else "."
    path = os.path.normpath(os.path.join(base, expect_str(data["path"], where.at("path"))))
    if not os.path.isfile(path):
        where.at("path").fail(f"no such file: {path}")
    names = lambda key: tuple(expect_str(v, where.at(key).at(i)) for i, v in enumerate(  # noqa: E731
        expect_list(data.get(key, []), where.at(key))))
    home = tuple(expect_vec(data["home"], where.at("home"), len(data["home"]))) if "home" in data else None
    key = f"urdf:{path}"
    try:
        _register_urdf(key, path, expect_str(data["base_link"], where.at("base_link")),
                       expect_str(data["tcp_frame"], where.at("tcp_frame")), names("finger_joints"),
                       names("finger_bodies"), home)
    except (RuntimeError, ValueError) as err:  # Drake cannot read it, or a link or joint it names is not there
        where.fail(f"{path}: {' '.join(str(err).split())[:300]}")
    return key


@functools.lru_cache(maxsize=16)
def _register_urdf(key, path, base_link, tcp_frame, finger_joints, finger_bodies, home) -> None:
    from ...arm.urdf_arm import description_from_urdf
    from ...robot import register_robot

    register_robot(key, description_from_urdf(path, base_link=base_link, tcp_frame=tcp_frame,
                                              finger_joints=finger_joints, finger_bodies=finger_bodies, home=home))


def arm_or_default(arm: tuple | None = None) -> tuple:
    """(robot description, X_world_base) of a problem's arm, as parse_stack reads it from the robot section; None:
    the default arm at the origin. Its description's reach band and base keep-out say where objects may stand."""
    return arm if arm is not None else (robot_description(DEFAULT_ARM), np.eye(4))


def base_xy(arm: tuple) -> tuple[float, float]:
    """The (x, y) of an arm's base in the world: its reach and its base's keep-out are measured from there."""
    X_world_base = arm[1]
    return float(X_world_base[0, 3]), float(X_world_base[1, 3])


def base_distance(xy, arm: tuple) -> float:
    """The horizontal distance of the point `xy` from the arm's base (its vertical axis)."""
    bx, by = base_xy(arm)
    return math.hypot(xy[0] - bx, xy[1] - by)


def metres(value: float) -> str:
    """A reach bound for a message: two decimals (0.80), three where it has them (0.805)."""
    return f"{value:.2f}" if round(value, 2) == value else f"{value:.3f}"


def parse_spread(data: dict[str, Any], where: Where) -> Spread:
    """The ``spots``, ``jitter_xy`` and ``yaw_range`` keys of a sampled block set or obstacle."""
    return Spread(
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
        at_most(value, MAX_BLOCKS, "blocks", where)
        names = [expect_str(name, where) for name in value]
        return [(name, expect_color(value[name], where.at(name), default_name=name)) for name in names]
    names = expect_list(value, where, "a mapping of colour names to colours, or a list of palette names", 1)
    at_most(names, MAX_BLOCKS, "blocks", where)
    result, seen = [], set()
    for i, name in enumerate(names):
        result.append((expect_str(name, where.at(i)), expect_color(name, where.at(i))))
        if name in seen:
            where.at(i).fail(f"colour {name!r} is listed twice")
        seen.add(name)
    return result


def at_most(items: Sequence[Any] | dict, limit: int, what: str, where: Where) -> None:
    """Fail when there are more than `limit` items (the scene checks compare every pair)."""
    if len(items) > limit:
        where.fail(f"too many {what}: {len(items)} (at most {limit})")


def sample_start_q(robot: _Robot, rng: np.random.Generator) -> tuple[float, ...]:
    """The start configuration, each joint moved by up to the jitter."""
    noise = rng.uniform(-robot.jitter, robot.jitter, size=len(robot.start_q))
    return tuple(float(q + d) for q, d in zip(robot.start_q, noise))
