"""The stacking schema's ``goal`` section: pairs, towers, drawn goals, one of several."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ...schema import (
    Where,
    describe,
    expect_int,
    expect_list,
    expect_mapping,
    expect_number,
    expect_str,
    expect_vec,
    get_field,
)
from .problem_parse import AT_POSE_KEYS, GOAL_KEYS
from .types import GoalSpec, PoseGoal


def parse_goal(value: Any, where: Where, block_names: Sequence[str], rng: np.random.Generator | None = None,
               seed: int = 0, nested: bool = False, surfaces: Sequence[str] = (), pose_of=None) -> GoalSpec:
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
                parse_goal(item, where.at("one_of").at(i), block_names, np.random.default_rng(0), seed, nested=True,
                           surfaces=surfaces, pose_of=pose_of)
        return parse_goal(items[chosen], where.at("one_of").at(chosen), block_names, rng, seed, nested=True,
                          surfaces=surfaces, pose_of=pose_of)
    for key in ("tower", "random_tower"):
        others = [k for k in data if k != key]
        if key in data and others:
            with_ = ("'on' or 'any_stack'" if set(others) <= {"on", "any_stack"} else ", ".join(map(repr, others)))
            where.at(key).fail(f"{key!r} cannot be combined with {with_}")
    if "on" in data and "random_on" in data:
        where.at("random_on").fail("'random_on' cannot be combined with 'on'")
    pairs: list[tuple[tuple[str, str], Where]] = []
    if "on" in data:
        pairs = _goal_on_pairs(data["on"], where.at("on"), block_names, surfaces)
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
    _check_goal_pairs(pairs, surfaces)
    any_stack = None
    if "any_stack" in data:
        any_stack = expect_int(data["any_stack"], where.at("any_stack"), minimum=2)
        if any_stack > len(block_names):
            where.at("any_stack").fail(
                f"a tower of {any_stack} needs more blocks than the {len(block_names)} there are"
            )
    at_pose = get_field(data, "at_pose", where, lambda v, w: _goal_at_pose(v, w, block_names, pose_of), ())
    return GoalSpec(on=tuple(pair for pair, _ in pairs), any_stack=any_stack, at_pose=at_pose)


def _goal_at_pose(value: Any, where: Where, block_names: Sequence[str], pose_of) -> tuple[PoseGoal, ...]:
    """``at_pose``: a list of {object, position [x, y, z], yaw}; each pose must rest on a surface
    (`pose_of(name, position, where)` checks it); an object at most once."""
    items = expect_list(value, where, "a list of {object, position, yaw}", 1)
    out: list[PoseGoal] = []
    for i, item in enumerate(items):
        w = where.at(i)
        data = expect_mapping(item, w, AT_POSE_KEYS, required=("object", "position"))
        name = _goal_name(data["object"], w.at("object"), block_names)
        if any(g.object == name for g in out):
            w.at("object").fail(f"{name!r} has two poses")
        position = expect_vec(data["position"], w.at("position"), 3)
        goal = PoseGoal(name, position, get_field(data, "yaw", w, expect_number, 0.0))
        if pose_of is not None:
            pose_of(goal, w.at("position"))
        out.append(goal)
    return tuple(out)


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


def _goal_pair(value: Any, where: Where, block_names: Sequence[str], surfaces: Sequence[str] = ()) -> tuple[str, str]:
    """A [top, bottom] pair (the bottom may be a surface)."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        where.fail(f"expected a [top, bottom] pair of block names, got {describe(value)}")
    if isinstance(value[1], str) and value[1] in surfaces:
        return (_goal_name(value[0], where.at(0), block_names), value[1])
    return (_goal_name(value[0], where.at(0), block_names), _goal_name(value[1], where.at(1), block_names))


def _goal_on_pairs(value: Any, where: Where, block_names: Sequence[str],
                   surfaces: Sequence[str] = ()) -> list[tuple[tuple[str, str], Where]]:
    """``on``: one [top, bottom] pair or a list of them."""
    if isinstance(value, (list, tuple)) and len(value) == 2 and all(isinstance(v, str) for v in value):
        return [(_goal_pair(value, where, block_names, surfaces), where)]
    items = expect_list(value, where, "a [top, bottom] pair or a list of pairs", 1)
    return [(_goal_pair(item, where.at(i), block_names, surfaces), where.at(i)) for i, item in enumerate(items)]


def _goal_tower_pairs(value: Any, where: Where, block_names: Sequence[str]) -> list[tuple[tuple[str, str], Where]]:
    """``tower``: block names bottom to top, turned into (top, bottom) pairs."""
    items = expect_list(value, where, "a list of block names, bottom to top", 2)
    names = [_goal_name(v, where.at(i), block_names) for i, v in enumerate(items)]
    for i, name in enumerate(names):
        if name in names[:i]:
            where.at(i).fail(f"block {name!r} appears twice in the tower")
    return [((names[i + 1], names[i]), where.at(i + 1)) for i in range(len(names) - 1)]


def _check_goal_pairs(pairs: list[tuple[tuple[str, str], Where]], surfaces: Sequence[str] = ()) -> None:
    """No block on itself, on two blocks, or under two blocks (a surface holds any number), and no cycles."""
    below: dict[str, str] = {}
    above: dict[str, str] = {}
    for (top, bottom), where in pairs:
        if top == bottom:
            where.fail(f"block {top!r} cannot be on itself")
        if top in below:
            where.fail(f"block {top!r} cannot be on both {below[top]!r} and {bottom!r}")
        if bottom in above and bottom not in surfaces:
            where.fail(f"block {bottom!r} cannot be under both {above[bottom]!r} and {top!r}")
        below[top], above[bottom] = bottom, top
        name = bottom
        while name != top and name in below:
            name = below[name]
        if name == top:
            where.fail(f"the goal pairs form a cycle through {top!r}")
