"""The navigation domain's problem schema: strict validation and seeded sampling of a yard.

Same conventions as tamp.problem (whose helpers it uses): every mistake raises ProblemError with
the one line "<path>: <field>: <message>"; the same file and seed always give the same NavProblem.
Objects, clutter and the robot's start are placed by seeded rejection sampling so that the robot
fits between any two objects and starts clear of everything.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...schema import (
    Where,
    get_field,
    renamed_key,
    describe,
    expect_color,
    expect_int,
    expect_mapping,
    expect_number,
    expect_str,
    expect_vec,
    number,
    parse_camera,
    vec,
)
from ...types import CameraSpec, Extras, ObstacleSpec
from .types import SHAPES, NavGoal, NavObject, NavProblem, RobotSpec, StandoffSpec

TOP_KEYS = ("name", "domain", "episode_time_limit_s", "yard", "camera", "robot", "objects", "clutter", "standoff", "goal")
YARD_KEYS = ("size", "color")
ROBOT_KEYS = ("size", "wheel_radius", "turning_radius", "start")
OBJECT_KEYS = ("shape", "size", "color", "position", "yaw")
CLUTTER_KEYS = ("boxes", "count", "size_min", "size_max", "color")
BOX_KEYS = ("size", "position", "yaw")
STANDOFF_KEYS = ("gap", "distance_tol", "facing_tol_deg")
GOAL_KEYS = ("investigate",)
OVERHEAD = CameraSpec(target=(0.0, 0.0, 0.0), distance=11.5, pitch=-math.pi / 2, yaw=0.0,
                      fov_y=math.radians(40.0), width=64, height=64)
PASSAGE = 0.2  # m: spare room beyond the robot's width kept between any two objects
EDGE_MARGIN = 0.3  # m: objects and clutter keep their footprint this far inside the yard
START_CLEARANCE = 0.3  # m: between the robot's bounding circle at its start and anything
TRIES = 2000


def parse_navigate(data: dict, source: str, seed: int) -> NavProblem:
    """Validate a navigation problem file's data and sample its yard with `seed`."""
    root = Where(str(source))
    data = renamed_key(data, "time_limit_s", "episode_time_limit_s", root)
    expect_mapping(data, root, TOP_KEYS, required=("objects", "goal"))
    name = get_field(data, "name", root, expect_str, "navigate")
    episode_limit = get_field(data, "episode_time_limit_s", root, number(positive=True), 30.0)
    yard_data = expect_mapping(data.get("yard", {}), root.at("yard"), YARD_KEYS)
    yw = root.at("yard")
    yard = get_field(yard_data, "size", yw, vec(2, positive=True), (8.0, 8.0))
    ground = expect_color(yard_data.get("color", [0.42, 0.47, 0.36]), yw.at("color"))
    camera = get_field(data, "camera", root, lambda v, w: parse_camera(v, w, OVERHEAD), OVERHEAD)
    robot, start = _robot(data.get("robot", {}), root.at("robot"), yard)
    standoff = _standoff(data.get("standoff", {}), root.at("standoff"))
    objects_w = root.at("objects")
    objects = _objects(data["objects"], objects_w)
    goal = _goal(data["goal"], root.at("goal"), [o["name"] for o in objects])
    rng = np.random.default_rng(int(seed))
    placed = _place_objects(objects, objects_w, yard, robot, rng, seed)
    if start is None:
        start = _sample_start(placed, yard, robot, rng, root.at("robot"), seed)
    else:
        _check_start(start, placed, robot, root.at("robot").at("start"))
    clutter = _clutter(data.get("clutter", {}), root.at("clutter"), yard, placed, start, robot, rng, seed)
    return NavProblem(name=name, source=str(source), seed=int(seed), yard=yard, ground_color=ground, camera=camera,
                      robot=robot, objects=tuple(placed), clutter=tuple(clutter), start_pose=start,
                      standoff=standoff, goal=goal, episode_time_limit_s=episode_limit,
                      extras=Extras({"sampled": True}))


def _robot(value: Any, where: Where, yard) -> tuple[RobotSpec, tuple[float, float, float] | None]:
    data = expect_mapping(value, where, ROBOT_KEYS)
    base = RobotSpec()
    robot = RobotSpec(size=get_field(data, "size", where, vec(3, positive=True), base.size),
                      wheel_radius=get_field(data, "wheel_radius", where, number(positive=True), base.wheel_radius),
                      turning_radius=get_field(data, "turning_radius", where, number(positive=True), base.turning_radius))
    if robot.wheel_radius * 2 > robot.size[2]:
        where.at("wheel_radius").fail(f"wheels of radius {robot.wheel_radius:g} m are taller than the robot "
                                      f"({robot.size[2]:g} m)")
    start = None
    if "start" in data:
        start = expect_vec(data["start"], where.at("start"), 3)
        _inside(start[:2], 0.0, yard, where.at("start"), "the robot's start")
    return robot, start


def _standoff(value: Any, where: Where) -> StandoffSpec:
    data = expect_mapping(value, where, STANDOFF_KEYS)
    base = StandoffSpec()
    facing = get_field(data, "facing_tol_deg", where, number(positive=True, maximum=90.0), None)
    return StandoffSpec(gap=get_field(data, "gap", where, number(minimum=0.0), base.gap),
                        distance_tol=get_field(data, "distance_tol", where, number(positive=True), base.distance_tol),
                        facing_tol=base.facing_tol if facing is None else math.radians(facing))


def _objects(value: Any, where: Where) -> list[dict]:
    if not isinstance(value, dict) or not value:
        where.fail(f"expected a mapping of object names to their shapes, got {describe(value)}")
    out = []
    for name, spec in value.items():
        w = where.named(str(name)) if isinstance(name, str) else where
        expect_str(name, where)
        if "(" in name or ")" in name or ":" in name or "=" in name:
            w.fail(f"object names may not contain '(', ')', ':' or '=' (labels are 'investigate(name):drive')")
        spec = expect_mapping(spec, w, OBJECT_KEYS, required=("shape", "size"))
        shape = expect_str(spec["shape"], w.at("shape"))
        if shape not in SHAPES:
            w.at("shape").fail(f"unknown shape {shape!r} (shapes: {', '.join(SHAPES)})")
        size = expect_vec(spec["size"], w.at("size"), 3, positive=True)
        if shape != "box" and abs(size[0] - size[1]) > 1e-9:
            w.at("size").fail(f"a {shape} has one diameter: sx and sy must be equal, got {describe(list(size))}")
        color = expect_color(spec.get("color", "grey"), w.at("color"))
        position = get_field(spec, "position", w, vec(2), None)
        yaw = get_field(spec, "yaw", w, number(), None)
        out.append({"name": name, "shape": shape, "size": size, "color": color, "position": position, "yaw": yaw,
                    "where": w})
    return out


def _goal(value: Any, where: Where, names: list[str]) -> NavGoal:
    data = expect_mapping(value, where, GOAL_KEYS, required=GOAL_KEYS)
    target = expect_str(data["investigate"], where.at("investigate"))
    if target not in names:
        where.at("investigate").fail(f"unknown object {target!r} (objects: {', '.join(names)})")
    return NavGoal(target)


def _inside(xy, radius: float, yard, where: Where, what: str, seed: int | None = None) -> None:
    hx, hy = yard[0] / 2, yard[1] / 2
    if abs(xy[0]) + radius > hx + 1e-9 or abs(xy[1]) + radius > hy + 1e-9:
        where.fail(f"{what} at {describe([round(v, 3) for v in xy])} does not fit inside the "
                   f"{yard[0]:g} x {yard[1]:g} m yard" + (f"; sampled with seed {seed}" if seed is not None else ""))


def _place_objects(objects: list[dict], where: Where, yard, robot: RobotSpec, rng, seed) -> list[NavObject]:
    """Fixed objects as given, the others sampled uniformly (rejection) with room for the robot between any two."""
    placed: list[NavObject] = []
    gap = 2 * robot.radius + PASSAGE

    def clear(o: NavObject) -> NavObject | None:
        for p in placed:
            if math.dist(o.position, p.position) < o.radius + p.radius + gap:
                return p
        return None

    for spec in objects:
        w = spec["where"]
        radius = NavObject(spec["name"], spec["shape"], spec["size"], spec["color"], (0.0, 0.0)).radius
        if spec["position"] is not None:
            o = NavObject(spec["name"], spec["shape"], spec["size"], spec["color"], tuple(spec["position"]),
                          spec["yaw"] if spec["yaw"] is not None else 0.0)
            _inside(o.position, o.radius + EDGE_MARGIN, yard, w.at("position"), f"object {o.name!r}")
            other = clear(o)
            if other is not None:
                w.at("position").fail(f"object {o.name!r} leaves no room for the robot between it and {other.name!r}")
            placed.append(o)
            continue
        lim = np.array(yard) / 2 - radius - EDGE_MARGIN
        if (lim <= 0).any():
            w.fail(f"object {spec['name']!r} does not fit inside the {yard[0]:g} x {yard[1]:g} m yard")
        for _ in range(TRIES):
            xy = tuple(float(v) for v in rng.uniform(-lim, lim))
            yaw = float(rng.uniform(-math.pi, math.pi)) if spec["yaw"] is None else spec["yaw"]
            o = NavObject(spec["name"], spec["shape"], spec["size"], spec["color"], xy, yaw)
            if clear(o) is None:
                placed.append(o)
                break
        else:
            w.fail(f"could not place object {spec['name']!r} with room around it in {TRIES} tries "
                   f"(seed {seed}); use a bigger yard or fewer objects")
    return placed


def _start_clear(xy, placed: list[NavObject], robot: RobotSpec) -> NavObject | None:
    for o in placed:
        if math.dist(xy, o.position) < o.radius + robot.radius + START_CLEARANCE:
            return o
    return None


def _sample_start(placed, yard, robot: RobotSpec, rng, where: Where, seed) -> tuple[float, float, float]:
    lim = np.array(yard) / 2 - robot.radius
    for _ in range(TRIES):
        xy = tuple(float(v) for v in rng.uniform(-lim, lim))
        if _start_clear(xy, placed, robot) is None:
            return (xy[0], xy[1], float(rng.uniform(-math.pi, math.pi)))
    where.fail(f"could not find a start clear of the objects in {TRIES} tries (seed {seed})")


def _check_start(start, placed, robot: RobotSpec, where: Where) -> None:
    other = _start_clear(start[:2], placed, robot)
    if other is not None:
        where.fail(f"the robot starts too close to {other.name!r} "
                   f"(its centre must be {other.radius + robot.radius + START_CLEARANCE:.2f} m away)")


def _clutter(value: Any, where: Where, yard, placed: list[NavObject], start, robot: RobotSpec, rng,
             seed) -> list[ObstacleSpec]:
    """The explicit `boxes` (each size, position [x, y], yaw), then `count` boxes sized uniformly in
    [size_min, size_max], clear of each object's close ring, of the start and of each other."""
    data = expect_mapping(value, where, CLUTTER_KEYS)
    color = expect_color(data.get("color", [0.45, 0.30, 0.15]), where.at("color"))
    out = _given_boxes(data.get("boxes", []), where.at("boxes"), yard, start, robot, color)
    circles: list[tuple[tuple[float, float], float]] = [(c.position[:2], 0.5 * math.hypot(*c.size[:2])) for c in out]
    count = get_field(data, "count", where, lambda v, w: expect_int(v, w, minimum=0, maximum=50), 0)
    lo = get_field(data, "size_min", where, vec(3, positive=True), (0.3, 0.3, 0.3))
    hi = get_field(data, "size_max", where, vec(3, positive=True), (0.9, 0.9, 0.8))
    for i, (a, b) in enumerate(zip(lo, hi)):
        if a > b:
            where.at("size_min").at(i).fail(f"{a:g} is above size_max[{i}] = {b:g}")
    for i in range(len(out), len(out) + count):
        for _ in range(TRIES):
            size = tuple(float(v) for v in rng.uniform(lo, hi))
            r = 0.5 * math.hypot(size[0], size[1])
            lim = np.array(yard) / 2 - r - EDGE_MARGIN
            if (lim <= 0).any():
                where.fail(f"clutter of size up to {describe(list(hi))} does not fit inside the yard")
            xy = tuple(float(v) for v in rng.uniform(-lim, lim))
            yaw = float(rng.uniform(-math.pi, math.pi))
            near_object = any(math.dist(xy, o.position) < o.radius + r + robot.half_length + 0.3 for o in placed)
            near_start = math.dist(xy, start[:2]) < r + robot.radius + START_CLEARANCE
            overlaps = any(math.dist(xy, c) < r + rc for c, rc in circles)
            if not (near_object or near_start or overlaps):
                out.append(ObstacleSpec(f"clutter_{i}", (size[0], size[1], size[2]), (xy[0], xy[1], size[2] / 2),
                                        yaw, color))
                circles.append((xy, r))
                break
        else:
            where.at("count").fail(f"could not place clutter box {i} clear of the objects in {TRIES} tries "
                                   f"(seed {seed}); ask for fewer")
    return out


def _given_boxes(value: Any, where: Where, yard, start, robot: RobotSpec, color) -> list[ObstacleSpec]:
    """Clutter boxes given pose by pose (an explicit scene): inside the yard and clear of the robot's start."""
    if not isinstance(value, list):
        where.fail(f"expected a list of boxes ({{size, position, yaw}}), got {describe(value)}")
    out = []
    for i, spec in enumerate(value):
        w = where.at(i)
        spec = expect_mapping(spec, w, BOX_KEYS, required=("size", "position"))
        size = expect_vec(spec["size"], w.at("size"), 3, positive=True)
        xy = expect_vec(spec["position"], w.at("position"), 2)
        yaw = get_field(spec, "yaw", w, number(), 0.0)
        r = 0.5 * math.hypot(size[0], size[1])
        _inside(xy, r, yard, w.at("position"), f"clutter box {i}")
        if math.dist(xy, start[:2]) < r + robot.radius:
            w.at("position").fail(f"clutter box {i} covers the robot's start")
        out.append(ObstacleSpec(f"clutter_{i}", (size[0], size[1], size[2]), (xy[0], xy[1], size[2] / 2), yaw, color))
    return out


def scene_data(problem: NavProblem) -> dict:
    """The problem as an explicit problem file's data: every pose given, nothing sampled, so
    `parse_navigate(scene_data(p), ...)` gives back the same yard (objects, clutter, start, goal)."""
    f = lambda x: float(x)  # noqa: E731  (plain floats for YAML)
    c, r = problem.camera, problem.robot
    return {
        "name": problem.name,
        "domain": problem.domain,
        "episode_time_limit_s": f(problem.episode_time_limit_s),
        "yard": {"size": [f(x) for x in problem.yard], "color": [f(x) for x in problem.ground_color]},
        "camera": {"target": [f(x) for x in c.target], "distance": f(c.distance), "pitch_deg": math.degrees(c.pitch),
                   "yaw_deg": math.degrees(c.yaw), "fov_y_deg": math.degrees(c.fov_y), "width": int(c.width),
                   "height": int(c.height)},
        "robot": {"size": [f(x) for x in r.size], "wheel_radius": f(r.wheel_radius),
                  "turning_radius": f(r.turning_radius), "start": [f(x) for x in problem.start_pose]},
        "objects": {o.name: {"shape": o.shape, "size": [f(x) for x in o.size], "color": [f(x) for x in o.color],
                             "position": [f(x) for x in o.position], "yaw": f(o.yaw)} for o in problem.objects},
        "clutter": {"boxes": [{"size": [f(x) for x in b.size], "position": [f(x) for x in b.position[:2]],
                               "yaw": f(b.yaw)} for b in problem.clutter],
                    "count": 0,
                    **({"color": [f(x) for x in problem.clutter[0].color]} if problem.clutter else {})},
        "standoff": {"gap": f(problem.standoff.gap), "distance_tol": f(problem.standoff.distance_tol),
                     "facing_tol_deg": math.degrees(problem.standoff.facing_tol)},
        "goal": {"investigate": problem.goal.investigate},
    }
