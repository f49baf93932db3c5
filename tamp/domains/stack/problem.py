"""The stacking problem's schema: table, camera, robot start, blocks, obstacles and goal, sampled.

Blocks and obstacles are either given explicitly or as a distribution: spots to choose from
(with jitter and a yaw range), or continuous positions in an area (rejection-sampled with a minimum
spacing or clearance); block colours may be drawn from a palette with held-out colours, and the
goal may be drawn too (random pairs or towers, one of several goals). Distributions are sampled
with ``numpy.random.default_rng(seed)``, so the same file, seed and split always give the same
`Problem`. ``problems/stack_obstacle.yaml`` and ``problems/stack_random.yaml`` are commented
examples. Mistakes raise `tamp.yaml_read.ProblemError` (one line, file and field). The sections are read in
`problem_parse`, drawn in `problem_sample` and `problem_goal`, checked in `problem_check` and written back
in `problem_write`; this module puts them together.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ...robot import robot_description
from ...schema import SPLITS
from ...schema import (
    Where,
    expect_mapping,
    expect_str,
    get_field,
    renamed_key,
    number,
    parse_camera,
)
from .problem_check import check_pose_reach, check_scene
from .problem_goal import parse_goal
from .problem_parse import DEFAULT_EPISODE_TIME_LIMIT_S, TOP_KEYS, parse_robot, parse_table, sample_start_q
from .problem_sample import parse_blocks, parse_obstacles
from .problem_surfaces import parse_surfaces, start_stacked, surface_under, table_surface
from ...types import Extras
from .types import CameraSpec, Problem, TableSpec

__all__ = ["parse_stack"]


def parse_stack(data: dict, source: str, seed: int, split: str = "train") -> Problem:
    """The stacking domain's schema (a top-level mapping already checked by problem_from_dict, which read its
    `domain:` key to choose this parser: the problem's `domain` is this domain's name).

    `split` "train" (the default) never draws a block distribution's ``held_out_colors``; "test" puts
    at least one of them in every world. A file without held-out colours gives the same world in both."""
    root = Where(str(source))
    if split not in SPLITS:
        root.at("split").fail(f"unknown split {split!r} (choose from {', '.join(SPLITS)})")
    data = renamed_key(data, "time_limit_s", "episode_time_limit_s", root)
    expect_mapping(data, root, TOP_KEYS, required=("robot", "blocks", "goal"))
    default_name = "problem" if str(source).startswith("<") else Path(str(source)).stem
    name = get_field(data, "name", root, expect_str, default_name)
    episode_limit = get_field(data, "episode_time_limit_s", root, number(positive=True), DEFAULT_EPISODE_TIME_LIMIT_S)
    table = get_field(data, "table", root, parse_table, TableSpec())
    declared = get_field(data, "surfaces", root, parse_surfaces, None)
    supports = None
    if declared is not None:  # with surfaces, the table is there only when the file gives it
        supports = ([table_surface(table)] if "table" in data else []) + declared
        if "table" in data and any(s.name == "table" for s in declared):
            root.at("surfaces").fail("a surface named 'table' and the 'table' key: give one of them")
    camera = get_field(data, "camera", root, parse_camera, CameraSpec())
    robot = parse_robot(data["robot"], root.at("robot"))
    # what the reach checks solve IK for, and whose reach band and base keep-out say where objects may stand
    arm = (robot_description(robot.model), np.array(robot.base, float))
    rng = np.random.default_rng(int(seed))
    has_table = declared is None or "table" in data
    blocks, pool = parse_blocks(data["blocks"], root.at("blocks"), table, rng, split, int(seed), supports, has_table,
                                arm)
    names = [b.spec.name for b in blocks]
    all_supports = supports if supports is not None else [table_surface(table)]
    specs = {b.spec.name: b.spec for b in blocks}

    def pose_of(goal, where):  # an at_pose pose must rest on a surface
        h = specs[goal.object].height
        if surface_under(goal.position[:2], all_supports, goal.position[2] - h / 2) is None:
            where.fail(f"{goal.object!r} at ({', '.join(f'{v:g}' for v in goal.position)}) rests on no surface "
                       f"(its centre must be half its height, {h / 2:g} m, above a surface's top)")
        check_pose_reach(goal, where, arm)

    goal = parse_goal(data["goal"], root.at("goal"), names, rng, int(seed), surfaces=[s.name for s in all_supports],
                      pose_of=pose_of)
    obstacles = get_field(data, "obstacles", root, lambda v, w: parse_obstacles(v, w, table, rng, blocks, int(seed),
                                                                             supports, has_table, arm), [])
    check_scene(blocks, obstacles, table, int(seed), supports, arm)
    surface_names = {s.name for s in all_supports}
    in_play = (supports is not None or any(bottom in surface_names for _, bottom in goal.on) or bool(goal.at_pose)
               or start_stacked([b.spec for b in blocks]))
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
        robot=robot.model,
        robot_base=robot.base,
        episode_time_limit_s=episode_limit,
        block_pool=pool if pool != tuple(names) else (),
        surfaces=tuple(supports or ()),
        extras=Extras({"sampled": any(p.sampled for p in blocks + obstacles) or robot.jitter > 0,
                       **({"surfaces_in_play": True} if in_play else {})}),
    )
