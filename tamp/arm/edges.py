"""Edge checks in bisection order: the same samples as Drake's CheckEdgeCollisionFree, but a
collision midway is found after a few checks instead of after half the edge (planners and
shortcutting mostly try edges that collide)."""
from __future__ import annotations

import functools
import weakref
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common import Parallelism


if TYPE_CHECKING:
    from ..state import WorldState
    from .world import ArmWorld

_SERIAL = Parallelism(False)
FIRST_SINGLES = 6  # bisection levels checked one call each; the rest go in one batch


@functools.lru_cache(maxsize=512)
def bisection_levels(n: int) -> tuple[np.ndarray, ...]:
    """Interior sample indices 1..n-1 grouped coarse to fine (midpoint, quarters, eighths, ...)."""
    levels, seen, width = [], set(), n
    while width > 1:
        lvl = sorted({int(k) for k in np.floor(np.arange(width / 2, n, width))} - seen - {0})
        if lvl:
            levels.append(np.array(lvl))
            seen.update(lvl)
        width /= 2
    rest = sorted(set(range(1, n)) - seen)
    if rest:
        levels.append(np.array(rest))
    return tuple(levels)


_arm_idx: "weakref.WeakKeyDictionary[World, np.ndarray]" = weakref.WeakKeyDictionary()


def _arm_indices(world: "ArmWorld") -> np.ndarray:
    idx = _arm_idx.get(world)
    if idx is None:
        idx = _arm_idx[world] = np.array([world.plant.GetJointByName(n).position_start()
                                          for n in world.robot_description.joint_names])
    return idx


def edge_free_bisect(world: "ArmWorld", q1: np.ndarray, q2: np.ndarray, state: "WorldState",
                     step: float | None = None) -> bool:
    """True when q2 and every `step` sample (default world.edge_step) strictly inside q1 -> q2 are free.

    q1 itself is taken as checked (planners only extend from valid states), as OMPL does.
    """
    q1, q2 = np.asarray(q1, float), np.asarray(q2, float)
    if not world.collision_free(q2, state):  # also attaches the held object in the checker
        return False
    d = q2 - q1
    n = max(1, int(np.ceil(float(np.linalg.norm(d)) / (step or world.edge_step))))
    if n == 1:
        return True
    checker = world.checker
    base, idx = world.positions(q1, state), _arm_indices(world)
    levels = bisection_levels(n)
    head = levels[:FIRST_SINGLES]
    tail = np.concatenate(levels[FIRST_SINGLES:]) if len(levels) > FIRST_SINGLES else np.zeros(0, int)
    for ks in (*head, tail):
        if len(ks) == 0:
            continue
        X = np.repeat(base[None, :], len(ks), axis=0)
        X[:, idx] = q1 + np.outer(ks / n, d)
        if not all(checker.CheckConfigsCollisionFree(list(X), _SERIAL)):
            return False
    return True
