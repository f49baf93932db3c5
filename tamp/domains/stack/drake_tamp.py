"""Import drake-tamp blocks-world problems (rvl-lab-utoronto/drake-tamp, "Learning to Search in TAMP
with Streams", RA-L 2023) as stacking problems of ours.

Their files (``experiments/blocks_world/data_generation/<set>/{train,test}/*.yaml``) hold ``arms`` (a
Panda at the origin), ``directive`` / ``planning_directive`` (the four-table scene), ``main_links``,
``surfaces``, ``objects`` (each with ``X_WO``, the pose of its BOTTOM as x, y, z, roll, pitch, yaw, a
``path`` to its SDF model and ``on-table: [table, link]`` or ``on-block: block``), ``run_attr`` (how
the generator drew it) and a ``goal`` (``[and, fact, ...]`` of ``on-table``, ``on-block`` and
``atworldpose`` facts). `convert` maps such a file to a problem in our stacking schema (the
``surfaces`` and explicit ``blocks`` with ``on`` of tamp/domains/stack/problem.py), frame to frame. The arm
is the one their ``arms`` names, a Panda (tamp/arm/panda.py) at its ``X_WB``; with ``robot="ur5"`` our UR5
stands there instead (it reaches less far than a Panda). `unreachable` names the objects the arm cannot take
from above.

``tamp.problem.load_problem`` reads these files as they are (`is_drake_tamp` recognises them; see
tamp.registry.IMPORTERS), so ``python -m tamp.solve THEIR_FILE.yaml`` plans on them.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from ...schema import Where, describe, expect_list, expect_mapping, expect_number, expect_str, expect_vec

__all__ = ["BLOCK_SIZE", "BLOCKER_SIZE", "IMPORTER", "Imported", "TABLES", "convert", "goal_stack_height",
           "import_data", "is_drake_tamp", "object_centres", "unreachable"]

# Their distinctive top-level keys: a file holding `objects` and any of the others is theirs.
MARK_KEYS = ("arms", "directive", "planning_directive", "main_links")
TOP_KEYS = ("arms", "directive", "planning_directive", "main_links", "surfaces", "objects", "goal", "run_attr")
OBJECT_KEYS = ("X_WO", "main_link", "on-table", "on-block", "path")
PREDICATES = ("on-table", "on-block", "atworldpose")
LINK = "base_link"  # the link of every table and object their generator writes

# Their directive (panda_station/directives/one_arm_blocks_world.yaml): four tables, each a 0.4 x 0.75 m
# top 0.025 m thick at z 0.325, centred 0.6 m from the robot base; the +-y ones are turned a quarter turn.
TABLE_TOP = (0.4, 0.75, 0.025)
TABLE_TOP_Z = 0.325
TABLES: dict[str, tuple[tuple[float, float], float]] = {  # name -> (centre xy, yaw)
    "red_table": ((0.6, 0.0), 0.0),
    "green_table": ((0.0, 0.6), math.pi / 2),
    "blue_table": ((-0.6, 0.0), 0.0),
    "purple_table": ((0.0, -0.6), math.pi / 2),
}
BLOCK_SIZE = 0.045  # their blocks: 4.5 cm cubes (0.05 kg)
BLOCKER_SIZE = (0.045, 0.045, 0.1)  # their blockers (models/blocks_world/sdf/blocker_block.sdf), movable
BLOCKER_MODEL = "blocker_block"
BLOCKER_COLOR = "grey"
# Colours for their numbered blocks (block0.sdf ...); their coloured ones (red_block.sdf ...) keep theirs.
CYCLE = ("red", "green", "blue", "yellow", "orange", "purple", "cyan", "magenta", "white", "black")
MODEL_COLORS = {"red": "red", "green": "green", "blue": "blue", "yellow": "yellow", "orange": "orange",
                "indigo": [0.29, 0.0, 0.51]}
# Every arm starts at its home in their scenes: the Panda's is Franka's ready pose (the TCP 0.59 m up over
# red_table), the UR5's upright (the TCP 1 m up, clear of every table and of a 6-high stack).
THEIR_ARM = "panda"  # the arm their files name (`arms: {panda: ...}`), ours of that name
ARM_KEYS = ("X_WB", "hand_name", "panda_name")
UPRIGHT_TOL = 1e-6  # rad: roll and pitch of an object must be 0 (we stack upright boxes)
Z_TOL = 0.005  # m: a bottom may sit this far from the top it is said to rest on (their stacks leave 1 mm)
REACH_YAWS = 4  # the top-down grasps tried per object: its yaw and each quarter turn
# Their benchmark bounds planning time only; a plan of many moves runs minutes of motion (a pick and place is
# 5-8 s), past our default limit (30 s) for the paper's few-block scenes.
EPISODE_TIME_LIMIT_S = 600.0


@dataclass(frozen=True)
class Imported:
    """A converted file: `data` in our schema, the objects our arm cannot reach ([(object, reason)]), the
    height of the goal's tallest tower (1: every goal block on a table) and their ``run_attr``."""

    data: dict
    unreachable: tuple[tuple[str, str], ...]
    goal_stack: int
    run_attr: dict


def is_drake_tamp(data: Any) -> bool:
    """Whether parsed YAML is a drake-tamp blocks-world problem: a mapping with ``objects`` and one of
    their scene keys (``arms``, ``directive``, ``planning_directive``, ``main_links``), and no ``domain``."""
    return (isinstance(data, dict) and "domain" not in data and "objects" in data
            and any(k in data for k in MARK_KEYS))


def convert(data: Any, source: str | os.PathLike = "<dict>", robot: str | None = None) -> dict:
    """Their problem (parsed YAML) as a problem dict of our stacking schema, with the arm their ``arms`` names at
    its ``X_WB`` (`robot` None: the Panda) or our `robot` ("ur5") at the origin; a malformed file raises
    `tamp.schema.ProblemError` (one line, file and field)."""
    root = Where(os.fspath(source))
    if not isinstance(data, dict):
        root.fail(f"expected a mapping at the top level, got {describe(data)}")
    expect_mapping(data, root, TOP_KEYS, required=("objects", "goal"))
    arm = _arm(data.get("arms"), root.at("arms"), robot)
    surfaces = _surfaces(data.get("surfaces", {name: [LINK] for name in TABLES}), root.at("surfaces"))
    objects = _objects(data["objects"], root.at("objects"), surfaces)
    blocks = []
    for name, spec in objects.items():
        block = {"name": name, "color": spec["color"], "size": spec["size"], "on": spec["on"],
                 "position": [spec["xyz"][0], spec["xyz"][1]], "yaw": spec["yaw"]}
        blocks.append(block)
    goal = _goal(data["goal"], root.at("goal"), objects, surfaces)
    stem = os.path.splitext(os.path.basename(os.fspath(source)))[0] or "drake_tamp"
    return {
        "name": stem,
        "domain": "stack",
        "episode_time_limit_s": EPISODE_TIME_LIMIT_S,
        "robot": arm,
        "surfaces": [{"name": n, "size": list(TABLE_TOP), "center_xy": list(TABLES[n][0]), "top_z": TABLE_TOP_Z,
                      "yaw": TABLES[n][1]} for n in surfaces],
        "blocks": blocks,
        "goal": goal,
    }


def _arm(arms: Any, where: Where, robot: str | None) -> dict:
    """Our ``robot`` section for their ``arms`` (one Panda: ``{panda: {X_WB: [x, y, z, roll, pitch, yaw], ...}}``),
    or for our arm `robot` in its place (at the origin, from its home)."""
    model = (robot or THEIR_ARM).lower()
    if model != THEIR_ARM:
        return {"model": model}
    base = [0.0, 0.0, 0.0, 0.0]
    if arms is not None:
        arms = expect_mapping(arms, where, (THEIR_ARM,))
        if THEIR_ARM in arms:
            at = where.at(THEIR_ARM)
            spec = expect_mapping(arms[THEIR_ARM], at, ARM_KEYS)
            if "X_WB" in spec:
                x, y, z, roll, pitch, yaw = expect_vec(spec["X_WB"], at.at("X_WB"), 6)
                if abs(roll) > UPRIGHT_TOL or abs(pitch) > UPRIGHT_TOL:
                    at.at("X_WB").fail("the arm's base must stand upright (roll and pitch 0)")
                base = [x, y, z, yaw]
    return {"model": THEIR_ARM, "base": base}


def import_data(data: Any, source: str | os.PathLike = "<dict>", robot: str | None = None) -> Imported:
    """`convert` with what a benchmark reports beside it (`unreachable`, `goal_stack_height`, ``run_attr``)."""
    ours = convert(data, source, robot)
    run_attr = data.get("run_attr") if isinstance(data.get("run_attr"), dict) else {}
    return Imported(ours, tuple(unreachable(ours)), goal_stack_height(ours), dict(run_attr))


def object_centres(ours: dict) -> dict[str, tuple[float, float, float, float]]:
    """{block: (x, y, z, yaw)} of the centres of a converted problem's blocks (z from what each rests on)."""
    tops = {s["name"]: s["top_z"] for s in ours.get("surfaces", [])}
    heights, out = {}, {}
    for b in ours["blocks"]:  # bottom first (convert's order)
        size = b["size"]
        h = float(size[2] if isinstance(size, (list, tuple)) else size)
        below = b["on"]
        z0 = tops[below] if below in tops else out[below][2] + heights[below] / 2
        heights[b["name"]] = h
        out[b["name"]] = (float(b["position"][0]), float(b["position"][1]), z0 + h / 2, float(b.get("yaw", 0.0)))
    return out


def unreachable(ours: dict) -> list[tuple[str, str]]:
    """[(object, reason)] for every pose of a converted problem its arm (at its base) cannot take a block at from
    above: each block's start centre, and each ``at_pose`` goal centre; a pose counts as reachable when the arm's
    IK (its robot description's) finds a configuration within the joint
    limits for the top-down grasp at the centre turned by the object's yaw or a quarter turn of it, and,
    with that turn, for the least an option rises above it (a pick's approach and lift, a place's
    rise after the release: `pick_rises`, `place_rises`)."""
    from ...robot import robot_description
    from ...geometry import pose_matrix
    from .refine import pick_rises, place_rises

    spec = ours.get("robot", {})
    robot = robot_description(spec.get("model", "ur5"))
    bx, by, bz, byaw = spec.get("base", (0.0, 0.0, 0.0, 0.0))
    arm = (robot, pose_matrix((bx, by, bz), byaw))
    out = []
    for name, (x, y, z, yaw) in object_centres(ours).items():
        if not _reachable((x, y, z), yaw, pick_rises(), arm):
            out.append((name, f"start centre ({x:.3f}, {y:.3f}, {z:.3f}) {math.hypot(x - bx, y - by):.2f} m from "
                              f"the base: no top-down grasp within the {robot.name}'s reach{_rising(pick_rises())}"))
    for pose in ours.get("goal", {}).get("at_pose", []):
        (x, y, z), yaw = pose["position"], pose.get("yaw", 0.0)
        if not _reachable((x, y, z), yaw, place_rises(), arm):
            out.append((pose["object"], f"goal centre ({x:.3f}, {y:.3f}, {z:.3f}) {math.hypot(x - bx, y - by):.2f} "
                                        f"m from the base: no top-down grasp within the {robot.name}'s reach"
                                        f"{_rising(place_rises())}"))
    return out


def _rising(rises: tuple[float, ...]) -> str:
    return f" that can rise {1000 * max(rises):.0f} mm" if rises else ""


def goal_stack_height(ours: dict) -> int:
    """The number of blocks in the goal's tallest tower (``goal.on`` chains; a block alone: 1; 0: no ``on``)."""
    below = {top: bottom for top, bottom in ours.get("goal", {}).get("on", [])}
    if not below:
        return 0

    blocks = {b["name"] for b in ours["blocks"]}

    def height(b: str, seen: frozenset = frozenset()) -> int:  # a goal with a loop is the schema's to refuse
        under = below.get(b)
        return 1 if under not in blocks or b in seen else 1 + height(under, seen | {b})

    return max(height(top) for top in below)


def _reachable(centre, yaw: float, rises: tuple[float, ...] = (), arm=None) -> bool:
    """Whether one top-down grasp turn at `centre` reaches it and each of `rises` (m) above it (`arm`: (robot
    description, X_world_base); None: the UR5 at the origin)."""
    from .samplers import reaches_from_above  # the geometric sampler's grasp

    return reaches_from_above(centre, yaw, rises, turns=REACH_YAWS, arm=arm)


# --------------------------------------------------------------------------------------------
# Sections


def _surfaces(value: Any, where: Where) -> list[str]:
    data = expect_mapping(value, where, allowed=list(value) if isinstance(value, dict) else ())
    for name, links in data.items():
        if name not in TABLES:
            where.at(name).fail(f"unknown table {name!r} (their blocks-world scene has {', '.join(TABLES)})")
        links = expect_list(links, where.at(name), "a list of link names", 1)
        if LINK not in links:
            where.at(name).fail(f"expected the link {LINK!r}, got {describe(links)}")
    if not data:
        where.fail("expected at least one table")
    return list(data)


def _model(path: str) -> str:
    return os.path.splitext(os.path.basename(path))[0]


def _color(name: str, model: str) -> Any:
    if model == BLOCKER_MODEL:
        return BLOCKER_COLOR
    stem = model.rstrip("0123456789")
    if stem.endswith("_block") and stem[: -len("_block")] in MODEL_COLORS:
        return MODEL_COLORS[stem[: -len("_block")]]
    digits = model[len(stem):] or name[len(name.rstrip("0123456789")):]
    return CYCLE[int(digits) % len(CYCLE)] if digits else CYCLE[0]


def _objects(value: Any, where: Where, surfaces: list[str]) -> dict[str, dict]:
    """The objects, each after the block it rests on, checked to rest where they say."""
    if not isinstance(value, dict) or not value:
        where.fail(f"expected a mapping of object names to objects (not empty), got {describe(value)}")
    objects = {}
    for name, obj in value.items():
        at = where.at(expect_str(name, where))
        obj = expect_mapping(obj, at, OBJECT_KEYS, required=("X_WO", "path"))
        pose = expect_vec(obj["X_WO"], at.at("X_WO"), 6)
        if abs(pose[3]) > UPRIGHT_TOL or abs(pose[4]) > UPRIGHT_TOL:
            at.at("X_WO").fail(f"roll and pitch must be 0 (upright objects only), got {pose[3]:g}, {pose[4]:g}")
        model = _model(expect_str(obj["path"], at.at("path")))
        if obj.get("main_link", LINK) != LINK:
            at.at("main_link").fail(f"expected {LINK!r}, got {describe(obj['main_link'])}")
        if ("on-table" in obj) == ("on-block" in obj):
            at.fail("expected exactly one of 'on-table' and 'on-block'")
        if "on-table" in obj:
            on = _table(obj["on-table"], at.at("on-table"), surfaces)
        else:
            on = expect_str(obj["on-block"], at.at("on-block"))
        size = list(BLOCKER_SIZE) if model == BLOCKER_MODEL else BLOCK_SIZE
        yaw = math.remainder(pose[5], 2 * math.pi)
        objects[name] = {"xyz": pose[:3], "yaw": yaw, "on": on, "size": size, "color": _color(name, model),
                         "where": at}
    objects = {name: objects[name] for name in _bottom_first(objects)}
    for name, spec in objects.items():
        below = spec["on"]
        if "on-block" not in value[name]:
            tx, ty = TABLES[below][0]
            if abs(spec["xyz"][2] - TABLE_TOP_Z) > Z_TOL:
                spec["where"].at("X_WO").fail(f"bottom at z {spec['xyz'][2]:g}, not on {below!r} (top at z "
                                              f"{TABLE_TOP_Z:g})")
            if not _over_table(spec["xyz"][:2], below):
                spec["where"].at("X_WO").fail(f"({spec['xyz'][0]:g}, {spec['xyz'][1]:g}) is not over {below!r} "
                                              f"(centred at ({tx:g}, {ty:g}))")
        elif below not in objects or below == name:
            spec["where"].at("on-block").fail(f"unknown block {below!r}" if below != name else "a block cannot rest "
                                              "on itself")
        else:
            lower = objects[below]
            top = lower["xyz"][2] + _height(lower["size"])
            if abs(spec["xyz"][2] - top) > Z_TOL:
                spec["where"].at("X_WO").fail(f"bottom at z {spec['xyz'][2]:g}, not on {below!r} (its top at "
                                              f"z {top:g})")
    return objects


def _height(size: Any) -> float:
    return float(size[2]) if isinstance(size, (list, tuple)) else float(size)


def _over_table(xy, table: str) -> bool:
    (cx, cy), yaw = TABLES[table]
    dx, dy = xy[0] - cx, xy[1] - cy
    c, s = math.cos(yaw), math.sin(yaw)
    u, v = c * dx + s * dy, -s * dx + c * dy  # in the table's frame
    return abs(u) <= TABLE_TOP[0] / 2 + Z_TOL and abs(v) <= TABLE_TOP[1] / 2 + Z_TOL


def _table(value: Any, where: Where, surfaces: list[str]) -> str:
    pair = expect_list(value, where, "[table, link]")
    if len(pair) != 2:
        where.fail(f"expected [table, link], got {describe(value)}")
    name = expect_str(pair[0], where.at(0))
    if name not in surfaces:
        where.at(0).fail(f"unknown table {name!r} (surfaces: {', '.join(surfaces)})")
    if pair[1] != LINK:
        where.at(1).fail(f"expected the link {LINK!r}, got {describe(pair[1])}")
    return name


def _bottom_first(objects: dict[str, dict]) -> list[str]:
    """The object names, each after the block it rests on (their order otherwise); a loop fails."""
    order, placed = [], set()

    def visit(name: str, path: tuple[str, ...]) -> None:
        if name in placed:
            return
        if name in path:
            loop = path[path.index(name):] + (name,)
            objects[name]["where"].at("on-block").fail(f"blocks rest on each other in a loop: {' on '.join(loop)}")
        below = objects[name]["on"]
        if below in objects:
            visit(below, path + (name,))
        placed.add(name)
        order.append(name)

    for name in objects:
        visit(name, ())
    return order


def _goal(value: Any, where: Where, objects: dict[str, dict], surfaces: list[str]) -> dict:
    facts = expect_list(value, where, "a goal fact or [and, fact, ...]", 1)
    if facts[0] == "and":
        items = [(where.at(i), f) for i, f in enumerate(facts) if i > 0]
    else:
        items = [(where, facts)]
    if not items:
        where.fail("expected at least one fact after 'and'")
    on, at_pose = [], []
    for at, fact in items:
        fact = expect_list(fact, at, "a fact [predicate, object, ...]", 1)
        pred = fact[0]
        if pred not in PREDICATES:
            at.at(0).fail(f"unknown predicate {describe(pred)} (known: {', '.join(PREDICATES)})")
        if len(fact) != 3:
            at.fail(f"expected [{pred}, object, {'[table, link]' if pred == 'on-table' else 'block' if pred == 'on-block' else 'X_WO'}], "
                    f"got {describe(fact)}")
        name = expect_str(fact[1], at.at(1))
        if name not in objects:
            at.at(1).fail(f"unknown object {name!r} (objects: {', '.join(objects)})")
        if pred == "on-table":
            on.append([name, _table(fact[2], at.at(2), surfaces)])
        elif pred == "on-block":
            below = expect_str(fact[2], at.at(2))
            if below not in objects or below == name:
                at.at(2).fail(f"unknown block {below!r}" if below != name else "a block cannot rest on itself")
            on.append([name, below])
        else:
            pose = expect_vec(fact[2], at.at(2), 6)
            if abs(pose[3]) > UPRIGHT_TOL or abs(pose[4]) > UPRIGHT_TOL:
                at.at(2).fail(f"roll and pitch must be 0 (upright objects only), got {pose[3]:g}, {pose[4]:g}")
            h = _height(objects[name]["size"])
            at_pose.append({"object": name, "position": [pose[0], pose[1], pose[2] + h / 2],
                            "yaw": math.remainder(pose[5], 2 * math.pi)})
    goal: dict = {}
    if on:
        goal["on"] = on
    if at_pose:
        goal["at_pose"] = at_pose
    return goal


@dataclass(frozen=True)
class Importer:
    """A foreign problem format tamp.problem reads (tamp.registry.IMPORTERS): `detect(data) -> bool`,
    `load(data, source, robot=None) -> (our problem dict, [note, ...])` (`robot`: an arm in place of theirs)."""

    name: str
    detect: Any
    load: Any


def _load(data: Any, source: str, robot: str | None = None) -> tuple[dict, list[str]]:
    imported = import_data(data, source, robot)
    arm = imported.data["robot"].get("model", "panda")
    notes = [f"{source}: unreachable by the {arm} at its base: "
             + "; ".join(f"{name}: {reason}" for name, reason in imported.unreachable)] if imported.unreachable else []
    return imported.data, notes


IMPORTER = Importer("drake-tamp", is_drake_tamp, _load)
