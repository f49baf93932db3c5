"""Checking a stacking scene as a whole: on the table, clear of the base, within reach, no overlaps."""
from __future__ import annotations

from typing import NoReturn

import numpy as np

from .footprints import TOUCH_TOL, boxes_overlap, extents_overlap, footprint, footprint_distance, z_extent
from .problem_parse import Placed, arm_or_default, base_distance, base_xy, metres
from .problem_surfaces import rests_on
from .types import BlockSpec, ObstacleSpec, TableSpec


def check_pose_reach(goal, where, arm) -> None:
    """An `at_pose` goal the arm cannot put its block at (no top-down grasp there within its joint limits, or none
    that can rise off the released block) fails here, before any search, as an out-of-reach block does. `arm`:
    (robot description, X_world_base) of the problem's robot."""
    from .refine import place_rises  # the motion layer: only for files with at_pose goals
    from .samplers import reaches_from_above

    x, y, z = goal.position
    robot = arm[0]
    near, far = robot.reach
    distance = base_distance((x, y), arm)
    if not near <= distance <= far or not reaches_from_above((x, y, z), goal.yaw, place_rises(), turns=4, arm=arm):
        where.fail(f"{goal.object!r} at ({x:g}, {y:g}, {z:g}) is out of reach of the {robot.name} ({distance:.2f} m "
                   f"from the "
                   f"base): no top-down place there within its joint limits that can rise "
                   f"{1000 * max(place_rises()):.0f} mm off the block (reachable {metres(near)}-{metres(far)} m "
                   "at the table's height, less higher up)")


def _kind(spec: BlockSpec | ObstacleSpec) -> str:
    """'block' or 'obstacle'."""
    return "block" if isinstance(spec, BlockSpec) else "obstacle"


def check_scene(blocks: list[Placed], obstacles: list[Placed], table: TableSpec, seed: int, supports=None,
                arm=None) -> None:
    """Every object on the table and clear of the robot's base, every block within reach and clear
    of the others. Objects are compared in space: side by side, or one resting on another, is fine;
    interpenetrating is not. `arm`: (robot description, X_world_base) of the problem's robot (None: the default arm
    at the origin), whose reach band and base keep-out are measured from its base."""
    robot, X_world_base = arm = arm_or_default(arm)
    base = base_xy(arm)
    (near, far), radius = robot.reach, robot.base_radius
    base_z = (X_world_base[2, 3] + robot.base_z[0], X_world_base[2, 3] + robot.base_z[1])
    at = "the origin" if base == (0.0, 0.0) else f"({base[0]:g}, {base[1]:g})"
    half = np.array(table.size[:2]) / 2
    lo, hi = np.array(table.center_xy) - half, np.array(table.center_xy) + half
    shapes = {id(p): footprint(p.spec) for p in blocks + obstacles}

    def fail(placed: Placed, message: str, other: Placed | None = None) -> NoReturn:
        """Fail about `placed` (and `other`), saying which seed sampled them if one was sampled."""
        sampled = placed.sampled or (other is not None and other.sampled)
        placed.where.fail(message + (f"; sampled with seed {seed}" if sampled else ""))

    specs = [p.spec for p in blocks + obstacles]
    for placed in blocks + obstacles:
        spec, corners = placed.spec, shapes[id(placed)]
        if supports is not None:  # with surfaces: each object rests on one (its centre over it), or on a block
            under = rests_on(spec, specs, supports)
            if under is None:
                fail(placed, f"{_kind(spec)} {spec.name!r} rests on no surface and no block")
            surface = next((s for s in supports if s.name == under), None)
            if surface is not None and not surface.holds_xy(spec.position[:2]):  # its centre of mass on it:
                fail(placed, f"{_kind(spec)} {spec.name!r} overhangs surface {under!r} past its centre")  # it stands
        elif (corners < lo - TOUCH_TOL).any() or (corners > hi + TOUCH_TOL).any():
            fail(placed, f"{_kind(spec)} {spec.name!r} is not fully on the table "
                 f"(x {lo[0]:g}..{hi[0]:g}, y {lo[1]:g}..{hi[1]:g})")
        if supports is None and z_extent(spec)[0] < table.top_z - TOUCH_TOL:
            fail(placed, f"{_kind(spec)} {spec.name!r} reaches below the table top (z = {table.top_z:g})")
        if footprint_distance(spec, base) < radius - TOUCH_TOL and extents_overlap(z_extent(spec), base_z):
            fail(placed, f"{_kind(spec)} {spec.name!r} overlaps the {robot.name} base (a cylinder of radius "
                 f"{radius:g} m at {at}, z {base_z[0]:g}..{base_z[1]:g})")
    for block in blocks:
        distance = base_distance(block.spec.position[:2], arm)
        if not near <= distance <= far:
            fail(block, f"block {block.spec.name!r} is out of reach of the {robot.name} ({distance:.2f} m from the "
                 f"base; reachable {metres(near)}-{metres(far)} m)")
    for i, block in enumerate(blocks):
        for other in blocks[:i] + obstacles:
            if boxes_overlap(block.spec, other.spec, shapes[id(block)], shapes[id(other)]):
                fail(block, f"block {block.spec.name!r} overlaps {_kind(other.spec)} {other.spec.name!r} "
                     f"({other.where.field})", other)
