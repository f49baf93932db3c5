"""Scenes of the kinds users write, drawn from a seed: explicit problem files (every pose given) with 2-6 blocks
of any colour and yaw, blockers and boxes, start stacks, one to three surfaces around the robot or the one
table, and every goal kind (`on` a block or a surface, `tower`, `any_stack`, `at_pose`, and mixes).

    data = user_scene(seed)                 # a problem file's data (a dict, as parsed YAML)
    problem = load_user_scene(seed)         # the same, checked and loaded (redrawn until it loads)

They are what a new user's first own files look like, for the crash hunt (benchmarks/crash_hunt.py), for
tests and for the learned models' data. Held-out split (`split="test"`): colours and layouts from parts of
each range the training split never draws (cyan, magenta and RGB colours; blocks turned past 0.6 rad).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

START_Q = [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]
TRAIN_COLOURS = ("red", "green", "blue", "yellow", "orange", "purple", "white", "black")
TEST_COLOURS = ("cyan", "magenta")
CUBE = 0.05
BLOCKER = [0.045, 0.045, 0.1]
# where a surface may stand: (centre x, y, yaw) around the base, within the UR5's reach from above
SURFACE_SPOTS = ((-0.55, 0.0, 0.0), (0.0, 0.55, math.pi / 2), (0.0, -0.55, math.pi / 2), (0.55, 0.0, 0.0))
SURFACE_SIZE = (0.36, 0.56, 0.05)
REACH = (0.32, 0.68)  # m from the base, horizontally: kept inside the problem check's 0.25-0.80
SPACING = 0.11  # m between block centres on a surface: the open fingers fit between two blocks
GOAL_KINDS = ("on_block", "on_surface", "tower", "any_stack", "at_pose", "mixed")


def user_scene(seed: int, split: str = "train") -> dict[str, Any]:
    """One scene's problem data, drawn with `seed` (the same seed, the same scene). It may fail the problem
    check (a tight draw); `load_user_scene` redraws until one loads."""
    rng = np.random.default_rng([seed, 0 if split == "train" else 1])
    surfaces = _surfaces(rng)
    blocks = _blocks(rng, surfaces, split)
    data: dict[str, Any] = {"name": f"user_scene_{seed}", "robot": {"start_q": _start(rng)}, "blocks": blocks}
    if surfaces:
        data["surfaces"] = surfaces
    elif rng.random() < 0.4:
        data["obstacles"] = [_obstacle(rng, blocks)]
    data["goal"] = _goal(rng, blocks, surfaces)
    return data


def load_user_scene(seed: int, split: str = "train", tries: int = 50):
    """`user_scene` checked and loaded: the first of seed's draws that loads (ProblemError after `tries`)."""
    from ...problem import ProblemError, problem_from_dict

    err: Exception | None = None
    for attempt in range(tries):
        data = user_scene(seed * 1000 + attempt, split)
        try:
            return problem_from_dict(data, source=data["name"])
        except ProblemError as e:
            err = e
    raise ProblemError(f"user_scene({seed}): no draw of {tries} loads (last: {err})")


def _start(rng: np.random.Generator) -> list[float]:
    return [round(q + float(rng.uniform(-0.2, 0.2)), 4) for q in START_Q]


def _surfaces(rng: np.random.Generator) -> list[dict]:
    """[] (the default table) half the time, else 1-3 tables around the robot at heights 0-0.3 m."""
    if rng.random() < 0.5:
        return []
    n = int(rng.integers(1, 4))
    spots = rng.choice(len(SURFACE_SPOTS), size=n, replace=False)
    out = []
    for i, k in enumerate(sorted(spots)):
        x, y, yaw = SURFACE_SPOTS[k]
        out.append({"name": f"table_{i}", "size": list(SURFACE_SIZE), "center_xy": [x, y],
                    "top_z": round(float(rng.choice([0.0, 0.1, 0.2, 0.3])), 3), "yaw": yaw})
    return out


def _free_spot(rng: np.random.Generator, taken: list, surface: dict | None) -> list[float] | None:
    """An [x, y] on `surface` (None: the default table's work area), within REACH, SPACING from every taken one."""
    for _ in range(200):
        if surface is None:
            xy = np.array([rng.uniform(-0.6, -0.25), rng.uniform(-0.25, 0.25)])
        else:
            c, yaw = np.array(surface["center_xy"]), surface["yaw"]
            local = np.array([rng.uniform(-0.12, 0.12), rng.uniform(-0.22, 0.22)])
            R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
            xy = c + R @ local
        if REACH[0] <= float(np.hypot(*xy)) <= REACH[1] and all(np.hypot(*(xy - t)) >= SPACING for t in taken):
            taken.append(xy)
            return [round(float(v), 4) for v in xy]
    return None


def _colour(rng: np.random.Generator, split: str, used: set) -> tuple[str, Any]:
    """(name, colour): a palette colour named after itself, or in the held-out split sometimes an RGB colour."""
    if split == "test" and rng.random() < 0.3:
        rgb = [round(float(v), 3) for v in rng.uniform(0.05, 0.95, 3)]
        return f"block{len(used)}", rgb
    pool = [c for c in (TRAIN_COLOURS + (TEST_COLOURS if split == "test" else ())) if c not in used]
    name = str(rng.choice(pool))
    return name, name


def _blocks(rng: np.random.Generator, surfaces: list[dict], split: str) -> list[dict]:
    n = int(rng.integers(2, 7))
    yaw_max = 0.6 if split == "train" else math.pi / 4
    taken: list = []
    used: set = set()
    blocks: list[dict] = []
    for _ in range(n):
        name, colour = _colour(rng, split, used)
        used.add(name)
        block: dict[str, Any] = {"name": name, "color": colour, "yaw": round(float(rng.uniform(-yaw_max, yaw_max)), 3)}
        cubes = [b for b in blocks if "size" not in b and not any(o.get("on") == b["name"] for o in blocks)]
        if cubes and rng.random() < 0.25:  # on top of a block already placed: a start stack
            block["on"] = str(rng.choice([b["name"] for b in cubes]))
        else:
            surface = surfaces[int(rng.integers(len(surfaces)))] if surfaces else None
            xy = _free_spot(rng, taken, surface)
            if xy is None:
                continue
            block["position"] = xy
            if surface is not None:
                block["on"] = surface["name"]
        blocks.append(block)
    if rng.random() < 0.3:  # a blocker, standing on a surface
        surface = surfaces[int(rng.integers(len(surfaces)))] if surfaces else None
        xy = _free_spot(rng, taken, surface)
        if xy is not None:
            blocker = {"name": "blocker", "color": "grey", "size": list(BLOCKER), "position": xy}
            if surface is not None:
                blocker["on"] = surface["name"]
            blocks.append(blocker)
    return blocks


def _obstacle(rng: np.random.Generator, blocks: list[dict]) -> dict:
    """A box on the default table, 4 cm clear of the blocks where a draw allows (the check refuses overlaps)."""
    taken = [np.array(b["position"]) for b in blocks if "position" in b]
    size = [round(float(v), 3) for v in (rng.uniform(0.04, 0.10), rng.uniform(0.04, 0.10), rng.uniform(0.06, 0.18))]
    for _ in range(200):
        xy = np.array([rng.uniform(-0.6, -0.25), rng.uniform(-0.25, 0.25)])
        if 0.28 <= float(np.hypot(*xy)) and all(np.hypot(*(xy - t)) >= 0.04 + 0.5 * max(size[:2]) + 0.036 for t in taken):
            break
    return {"name": "box", "size": size, "position": [round(float(v), 4) for v in xy],
            "yaw": round(float(rng.uniform(-0.5, 0.5)), 3)}


def _goal(rng: np.random.Generator, blocks: list[dict], surfaces: list[dict]) -> dict:
    cubes = [b["name"] for b in blocks if "size" not in b]
    surface_names = [s["name"] for s in surfaces] or ["table"]
    kind = str(rng.choice(GOAL_KINDS))
    if len(cubes) < 2:
        kind = "on_surface" if cubes else "at_pose"
    pick = lambda k: [str(c) for c in rng.choice(cubes, size=k, replace=False)]  # noqa: E731
    if kind == "on_block":
        return {"on": pick(2)}
    if kind == "on_surface":
        return {"on": [str(rng.choice(cubes or [blocks[0]["name"]])), str(rng.choice(surface_names))]}
    if kind == "tower":
        return {"tower": pick(int(rng.integers(2, min(4, len(cubes)) + 1)))}
    if kind == "any_stack":
        return {"any_stack": int(rng.integers(2, min(3, len(cubes)) + 1))}
    pose = _goal_pose(rng, blocks, surfaces)
    if kind == "at_pose" or pose is None:
        return {"at_pose": [pose]} if pose is not None else {"on": pick(2)}
    top, bottom = pick(2)
    if pose["object"] in (top, bottom):
        return {"at_pose": [pose]}
    return {"on": [top, bottom], "at_pose": [pose]}


def _goal_pose(rng: np.random.Generator, blocks: list[dict], surfaces: list[dict]) -> dict | None:
    """An `at_pose` goal: a cube to a free spot of a surface (the default table's top at z = 0)."""
    cubes = [b for b in blocks if "size" not in b]
    if not cubes:
        return None
    taken = [np.array(b["position"]) for b in blocks if "position" in b]
    surface = surfaces[int(rng.integers(len(surfaces)))] if surfaces else None
    xy = _free_spot(rng, taken, surface)
    if xy is None:
        return None
    top = surface["top_z"] if surface is not None else 0.0
    block = cubes[int(rng.integers(len(cubes)))]
    return {"object": block["name"], "position": [xy[0], xy[1], round(top + CUBE / 2, 4)],
            "yaw": round(float(rng.uniform(-0.5, 0.5)), 3)}
