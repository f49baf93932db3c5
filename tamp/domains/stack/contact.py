"""Quasi-static contact rules for grasping and releasing blocks (the outcomes execution checks).

A grasp succeeds only if the closing fingers reach the block (centred between the pads, pads
on its side faces) and sweep through no other block on the way closed (that is how the papers'
"blue block stopped the gripper" failure happens). A released block falls straight down onto
the highest thing under its footprint: the table, or a block, and then it stands only if its centre
of mass is over that block's top face with COM_MARGIN to spare along both of the block's axes (1.5 cm
of a 5 cm cube's centre). Drake's simulator (sim.py) is the reference: with a 1 cm drop a 5 cm cube
2.0 cm off its support's centre stands there and one 2.25 cm off topples; the margin keeps the
kinematic rule on the safe side of that edge, so it accepts nothing physics rejects.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...arm.ur5 import GRIPPER_MAX
from ...state import WorldState
from .footprints import footprints_overlap
from .options import SymbolicState

STACK_TOLERANCE = 0.035  # m: reading the symbolic state, a block stands on another within this of its top centre
COM_MARGIN = 0.01  # m: a released block's centre of mass must be this far inside its support's top face
GRASP_TOL_Y = 0.015  # m: block centre off the closing axis that the fingers still centre
GRASP_TOL_X = 0.015  # m: block centre off the pad's width direction
GRASP_TOL_Z = 0.015  # m: block centre off the TCP along the approach axis
GRASP_TOL_YAW = np.deg2rad(12.0)  # pads must meet a side face within this angle
MAX_TILT = np.deg2rad(15.0)  # the gripper must point down within this angle to grasp or release
MAX_DROP = 0.03  # m: a block released higher than this above its support falls over


@dataclass(frozen=True)
class Outcome:
    """Result of a grasp or release: ok, why not, and the new state when ok."""

    ok: bool
    reason: str = ""
    state: WorldState | None = None
    kind: str = ""  # the rule that failed (a solve's diagnosis counts them per option)


def _wrap_quarter(a: float) -> float:
    """An angle folded into [-pi/4, pi/4) (a cube looks the same every quarter turn)."""
    return float((a + np.pi / 4) % (np.pi / 2) - np.pi / 4)


def _tilt(X_tcp: np.ndarray) -> float:
    return float(np.arccos(np.clip(-X_tcp[2, 2], -1.0, 1.0)))


def grasp(world, state: WorldState, block: str, closed: float | None = None) -> Outcome:
    """Close the gripper at state.q on `block`; on success the block is held, centred in the grasp."""
    if state.held is not None:
        return Outcome(False, f"already holding {state.held}", kind="already_holding")
    X_tcp = world.fk(state.q)
    B = state.object_poses[block]
    size = world.problem.block(block).size
    rel = np.linalg.inv(X_tcp) @ B
    x, y, z = rel[:3, 3]
    yaw_err = _wrap_quarter(np.arctan2(rel[1, 0], rel[0, 0]))
    if _tilt(X_tcp) > MAX_TILT:
        return Outcome(False, f"gripper tilted {np.degrees(_tilt(X_tcp)):.0f} deg from vertical at grasp of {block}",
                       kind="grasp_tilt")
    if abs(y) > GRASP_TOL_Y or abs(x) > GRASP_TOL_X or abs(z) > GRASP_TOL_Z:
        return Outcome(False, f"fingers missed {block} (offset {100*x:.1f}, {100*y:.1f}, {100*z:.1f} cm in the tool frame)",
                       kind="grasp_offset")
    if abs(yaw_err) > GRASP_TOL_YAW:
        return Outcome(False, f"pads met {block} at {np.degrees(yaw_err):.0f} deg off its faces", kind="grasp_yaw")
    # Sweep the fingers closed with the target block out of the way: any contact is another block.
    closed = size if closed is None else closed
    parked = dict(state.object_poses)
    far = np.eye(4)
    far[:3, 3] = [0.0, 0.0, -5.0]
    parked[block] = far
    probe = WorldState(q=state.q, gripper=state.gripper, object_poses=parked)
    for g in np.linspace(state.gripper, closed, 6):
        if not world.collision_free(state.q, probe.with_q(state.q, gripper=g)):
            hit = _nearest_other_block(world, state, block)
            return Outcome(False, f"{hit} block stopped the gripper closing on {block}", kind="finger_collision")
    # The fingers centre the block on the closing axis and square it to the pads.
    centred = np.array(rel)
    centred[1, 3] = 0.0
    c, s = np.cos(-yaw_err), np.sin(-yaw_err)
    centred[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ rel[:3, :3]
    return Outcome(True, state=state.grasped(block, centred, gripper=closed))


def _nearest_other_block(world, state: WorldState, block: str) -> str:
    p = world.fk(state.q)[:3, 3]
    others = [n for n in state.object_poses if n != block]
    return min(others, key=lambda n: np.linalg.norm(state.object_poses[n][:3, 3] - p)) if others else "another"


def release(world, state: WorldState, opened: float = GRIPPER_MAX) -> Outcome:
    """Open the gripper: the held block falls straight down onto its support and rests there."""
    if state.held is None:
        return Outcome(False, "nothing to release", kind="nothing_held")
    name = state.held
    size = world.problem.block(name).size
    B = world.fk(state.q) @ state.grasp
    tilt = float(np.arccos(np.clip(B[2, 2], -1.0, 1.0)))
    if tilt > MAX_TILT:
        return Outcome(False, f"{name} released tilted {np.degrees(tilt):.0f} deg; it falls over", kind="release_tilt")
    bottom = B[2, 3] - size / 2
    support_top, support = world.problem.table.top_z, "table"
    mine = _footprint(B, size)
    for other, T in state.object_poses.items():  # the highest block under the released block's footprint
        top = T[2, 3] + world.problem.block(other).size / 2
        if other != name and top > support_top and footprints_overlap(
                mine, _footprint(T, world.problem.block(other).size)):
            support_top, support = top, other
    if support != "table":
        T = state.object_poses[support]
        if not com_over(B, T, world.problem.block(support).size):
            d = float(np.linalg.norm(B[:2, 3] - T[:2, 3]))
            return Outcome(False, f"{name} released {100*d:.1f} cm off {support}'s centre: its centre of mass "
                                  f"is not over {support} ({100*COM_MARGIN:.0f} cm inside its edge); it topples",
                           kind="support_offset")
    drop = bottom - support_top
    if drop < -0.005:
        return Outcome(False, f"{name} released {100*-drop:.1f} cm inside {support}", kind="release_inside")
    if drop > MAX_DROP:
        return Outcome(False, f"{name} dropped from {100*drop:.1f} cm above {support}; it falls over",
                       kind="release_drop")
    rest = np.eye(4)
    yaw = np.arctan2(B[1, 0], B[0, 0])
    rest[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    rest[:3, 3] = [B[0, 3], B[1, 3], support_top + size / 2]
    return Outcome(True, state=state.released(rest, gripper=opened))


def com_over(B: np.ndarray, T: np.ndarray, support_size: float, margin: float = COM_MARGIN) -> bool:
    """Whether the centre of a block at pose B lies over the top face of the block at T, `margin`
    inside its edges (measured along T's own axes)."""
    d = T[:2, :2].T @ (B[:2, 3] - T[:2, 3])
    return bool(np.abs(d).max() <= support_size / 2 - margin)


def _footprint(X: np.ndarray, size: float) -> np.ndarray:
    """(4, 2) corners of a cube's footprint at pose X."""
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * size / 2
    return local @ X[:2, :2].T + X[:2, 3]


def symbolic_state(world, state: WorldState) -> SymbolicState:
    """Which block stands on which, read off the geometry (within STACK_TOLERANCE of a top centre)."""
    on = set()
    names = world.problem.block_names
    for a in names:
        if a == state.held:
            continue
        A = state.object_poses[a]
        for b in names:
            if b == a or b == state.held:
                continue
            Bp = state.object_poses[b]
            dz = A[2, 3] - Bp[2, 3]
            expect = (world.problem.block(a).size + world.problem.block(b).size) / 2
            if abs(dz - expect) < 0.01 and np.linalg.norm(A[:2, 3] - Bp[:2, 3]) <= STACK_TOLERANCE:
                on.add((a, b))
    return SymbolicState(names, frozenset(on), held=state.held)
