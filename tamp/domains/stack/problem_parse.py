"""The stacking schema's sections before sampling: keys and limits, the table, the robot, positions,
colours and counts."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ...arm.ur5 import GRIPPER_MAX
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

TOP_KEYS = ("name", "domain", "episode_time_limit_s", "table", "surfaces", "camera", "robot", "blocks", "obstacles",
            "goal")
SURFACE_KEYS = ("name", "size", "center_xy", "top_z", "yaw", "color")
TABLE_KEYS = ("size", "center_xy", "top_z", "color")
ROBOT_KEYS = ("start_q", "start_q_jitter", "start_gripper")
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
    """The ``robot`` section."""
    data = expect_mapping(value, where, ROBOT_KEYS, required=("start_q",))
    return _Robot(
        start_q=expect_vec(data["start_q"], where.at("start_q"), NUM_JOINTS),
        jitter=get_field(data, "start_q_jitter", where, number(minimum=0.0), 0.0),
        gripper=get_field(data, "start_gripper", where, number(minimum=0.0, maximum=GRIPPER_MAX), GRIPPER_MAX),
    )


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
