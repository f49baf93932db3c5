"""Which blocks can rest locked through one step of a physics run, and the guard that proves it afterwards.

A block at rest that stands statically on a support (upright, its centre of mass inside what it stands on, that
support itself at rest or fixed) and that nothing moving touches receives only gravity and its supports' forces,
so it stays where it is. Through one step of the plan such a block is locked (its floating joint, so SAP drops its
six velocities) and its contacts with other resting or fixed bodies are filtered out (the hydroelastic contact
surfaces of resting blocks were most of a step's cost). Whether the premise held is checked after every simulator
step: a contact between a locked block and anything that moves (the arm, the fingers, a free block) breaks it, and
the run then goes back to the step's start and runs it again with every block free (`sim.simulate(fast=False)`
never locks). Blocks the step names (its block, its target, what a picked block stands on) and the held block are
never locked in the sub-actions that touch them (TOUCHING_SUBACTIONS); in a transit (the approach to a pick, the
retreat after a place) every block at rest may be locked, the guard catching a touch.
"""
from __future__ import annotations

import numpy as np

from .sim_build import rests_on_a_surface

TOUCHING_SUBACTIONS = ("grasp", "close_gripper", "lift", "add_to_stack", "open_gripper")  # meant to touch blocks
# m/s: a block slower than this (and turning slower than REST_SPIN) counts as at rest. 2 mm/s was not: a block
# settling at 1-2 mm/s after a place, locked, missed the mm it would have crept into the arm's later path, and two
# plans of the corpus passed fast that fail in full (benchmarks/physics_fast.py); at 0.1 mm/s that plan fails alike
REST_SPEED = 1e-4
REST_SPIN = 1e-3     # rad/s
STABLE_MARGIN = 0.005  # m: ... and stands statically when its centre lies this far inside the top it stands on
UPRIGHT_COS = float(np.cos(np.radians(1.0)))
SEAT_TOL = 0.002     # m: a block's bottom this close to the top under it stands on it


def lockable(problem, poses: dict[str, np.ndarray], speeds: dict[str, tuple[float, float]],
             keep_free: set[str], touching: dict[str, set[str]], fixed: dict[str, np.ndarray] | None = None) -> set[str]:
    """The blocks that may be locked through a step: at rest (`speeds`: (m/s, rad/s) per free block), not in
    `keep_free`, standing statically on a support surface, a welded block (`fixed`: name -> pose) or a lockable
    block, and touching (`touching`: block -> the moving bodies in contact with it now, free blocks by name,
    "arm" for the robot) only lockable blocks. `poses` holds the free blocks' world poses (4x4)."""
    fixed = fixed or {}
    candidates = {n for n, (v, w) in speeds.items()
                  if n not in keep_free and v < REST_SPEED and w < REST_SPIN and poses[n][2, 2] >= UPRIGHT_COS}
    # support chains, from the bottom up: a block on a surface, then blocks on lockable blocks
    locked: set[str] = set()
    pending = sorted(candidates, key=lambda n: poses[n][2, 3])
    for n in pending:
        X = poses[n]
        if _supported(problem, n, X, {**fixed, **{m: poses[m] for m in locked}}):
            locked.add(n)
    # nothing that moves may touch a locked block: drop the ones touching a free body until none does
    changed = True
    while changed:
        changed = False
        for n in sorted(locked):
            if any(other not in locked for other in touching.get(n, ())):
                locked.discard(n)
                changed = True
        for n in sorted(locked):  # a block on one no longer locked loses its support: it is free too
            if not _supported(problem, n, poses[n], {**fixed, **{m: poses[m] for m in locked if m != n}}):
                locked.discard(n)
                changed = True
    return locked


def _supported(problem, name: str, X: np.ndarray, under: dict[str, np.ndarray]) -> bool:
    """Whether block `name` at X stands statically on a support surface or on one of the blocks `under`."""
    return rests_on_a_surface(problem, problem.block(name), X) or any(
        _stands_statically_on(problem, name, X, m, U) for m, U in under.items())


def _stands_statically_on(problem, name: str, X: np.ndarray, under: str, U: np.ndarray) -> bool:
    """Whether block `name` (pose X) sits on the top face of block `under` (pose U, upright), its centre of mass
    STABLE_MARGIN or more inside that top face."""
    if U[2, 2] < UPRIGHT_COS:
        return False
    top = U[2, 3] + problem.block(under).height / 2
    if abs(X[2, 3] - problem.block(name).height / 2 - top) > SEAT_TOL:
        return False
    local = U[:3, :3].T @ (X[:3, 3] - U[:3, 3])
    half = np.asarray(problem.block(under).dims[:2]) / 2 - STABLE_MARGIN
    return bool(np.all(np.abs(local[:2]) <= half))
