"""Quasi-static contact rules for grasping and releasing blocks (the outcomes execution checks).

A grasp succeeds only if the closing fingers reach the block (centred between the pads, pads
on its side faces) and sweep through no other block on the way closed (that is how the papers'
"blue block stopped the gripper" failure happens). A released block falls straight down onto
the highest thing under its footprint: the table, or a block, and then it stands only if its centre
of mass is over that block's top face with COM_MARGIN to spare along both of the block's axes (1.5 cm
of a 5 cm cube's centre), and every block down the stack under it carries the blocks above it with their
joint centre of mass over its top, the same margin inside. Drake's simulator (sim.py) is the reference
(benchmarks/release.py): dropped 0.5-1.5 cm, a 5 cm cube 2.0 cm off its support's centre along its axis
stands and one 2.25 cm off topples (1.75 and 2.0 cm from a 2-3 cm drop); the margin keeps the rule 0.5 cm
inside that edge at the 1 cm drop a planned place makes, which is what a support's own landing may drift.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...state import WorldState
from .footprints import footprints_overlap, pose_corners
from .facts import block_under
from .types import GRIPPER_OPEN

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
    refused = grasp_pose_refusal(world, state, block, X_tcp)
    if refused is not None:
        return refused
    B = state.object_poses[block]
    spec = world.problem.block(block)
    rel = np.linalg.inv(X_tcp) @ B
    yaw_err = _wrap_quarter(np.arctan2(rel[1, 0], rel[0, 0]))
    # Sweep the fingers closed with the target block out of the way: any contact is another block.
    dx, dy = spec.dims[:2]
    if closed is None:  # the block's width across the pads (a cube's edge)
        closed = spec.size if spec.is_cube else float(abs(rel[1, 0]) * dx + abs(rel[1, 1]) * dy)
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
    centred[1, 3] = 0.0  # (a box keeps its height offset: the TCP stays where it closed, at its top)
    c, s = np.cos(-yaw_err), np.sin(-yaw_err)
    centred[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ rel[:3, :3]
    return Outcome(True, state=state.grasped(block, centred, gripper=closed))


def grasp_pose_refusal(world, state: WorldState, block: str, X_tcp: np.ndarray) -> Outcome | None:
    """The grasp rules that read the tool pose alone (tilt, offset, yaw against `block`): the failing
    Outcome, or None. A planner judges a proposed grasp by them before planning motion to it."""
    B = state.object_poses[block]
    spec = world.problem.block(block)
    rel = np.linalg.inv(X_tcp) @ B
    x, y, z = rel[:3, 3]
    z -= grasp_dz(spec)  # a tall box is held at its top (its centre below the TCP, +z in the tool frame)
    yaw_err = _wrap_quarter(np.arctan2(rel[1, 0], rel[0, 0]))
    if _tilt(X_tcp) > MAX_TILT:
        return Outcome(False, f"gripper tilted {np.degrees(_tilt(X_tcp)):.0f} deg from vertical at grasp of {block}",
                       kind="grasp_tilt")
    if abs(y) > GRASP_TOL_Y or abs(x) > GRASP_TOL_X or abs(z) > GRASP_TOL_Z:
        return Outcome(False, f"fingers missed {block} (offset {100*x:.1f}, {100*y:.1f}, {100*z:.1f} cm in the tool frame)",
                       kind="grasp_offset")
    if abs(yaw_err) > GRASP_TOL_YAW:
        return Outcome(False, f"pads met {block} at {np.degrees(yaw_err):.0f} deg off its faces", kind="grasp_yaw")
    return None


def grasp_dz(spec) -> float:
    """How far above a block's centre the TCP grasps it: 0 for a cube, the top (a cube's worth of its
    narrower side) of a box taller than it is wide."""
    w = min(spec.dims[:2])
    return max(0.0, spec.height / 2 - w / 2)


def _nearest_other_block(world, state: WorldState, block: str) -> str:
    p = world.fk(state.q)[:3, 3]
    others = [n for n in state.object_poses if n != block]
    return min(others, key=lambda n: np.linalg.norm(state.object_poses[n][:3, 3] - p)) if others else "another"


def release(world, state: WorldState, opened: float = GRIPPER_OPEN, X_tcp: np.ndarray | None = None) -> Outcome:
    """Open the gripper: the held block falls straight down onto its support and rests there. With `X_tcp`,
    as if the tool were there (a planner judges a proposed release before planning motion to it)."""
    if state.held is None:
        return Outcome(False, "nothing to release", kind="nothing_held")
    name = state.held
    problem = world.problem
    dims = problem.block(name).dims
    B = (world.fk(state.q) if X_tcp is None else np.asarray(X_tcp, float)) @ state.grasp
    tilt = float(np.arccos(np.clip(B[2, 2], -1.0, 1.0)))
    if tilt > MAX_TILT:
        return Outcome(False, f"{name} released tilted {np.degrees(tilt):.0f} deg; it falls over", kind="release_tilt")
    bottom = B[2, 3] - dims[2] / 2
    support_top, support = support_under(world, state, name, B)
    surfaces = {"table"} | {s.name for s in problem.surfaces}
    if not support:
        return Outcome(False, f"{name} released over no surface and no block; it falls", kind="support_offset")
    if support not in surfaces:
        T = state.object_poses[support]
        if not com_over(B, T, problem.block(support).dims):
            d = float(np.linalg.norm(B[:2, 3] - T[:2, 3]))
            return Outcome(False, f"{name} released {100*d:.1f} cm off {support}'s centre: its centre of mass "
                                  f"is not over {support} ({100*COM_MARGIN:.0f} cm inside its edge); it topples",
                           kind="support_offset")
    drop = bottom - support_top
    if support not in surfaces:
        toppled = _tower_refusal(problem, state, name, B, support)
        if toppled:
            return Outcome(False, toppled, kind="tower_offset")
    if drop < -0.005:
        return Outcome(False, f"{name} released {100*-drop:.1f} cm inside {support}", kind="release_inside")
    if drop > MAX_DROP:
        return Outcome(False, f"{name} dropped from {100*drop:.1f} cm above {support}; it falls over",
                       kind="release_drop")
    rest = np.eye(4)
    yaw = np.arctan2(B[1, 0], B[0, 0])
    rest[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    rest[:3, 3] = [B[0, 3], B[1, 3], support_top + dims[2] / 2]
    return Outcome(True, state=state.released(rest, gripper=opened))


def support_under(world, state: WorldState, name: str, B: np.ndarray) -> tuple[float, str]:
    """(top z, name) of what the block `name` at pose B would fall onto: the highest block under its footprint,
    else the highest surface under its centre, else the table; (-inf, "") when there is nothing under it."""
    problem = world.problem
    dims = problem.block(name).dims
    if problem.surfaces:  # the highest surface under the block's centre (none: it falls to the floor)
        under = [s for s in problem.surfaces if s.holds_xy(B[:2, 3])]
        top_s = max(under, key=lambda s: s.top_z) if under else None
        support_top, support = (top_s.top_z, top_s.name) if top_s is not None else (-np.inf, "")
    else:
        support_top, support = problem.table.top_z, "table"
    mine = pose_corners(B, dims)
    for other, T in state.object_poses.items():  # the highest block under the released block's footprint
        odims = problem.block(other).dims
        top = T[2, 3] + odims[2] / 2
        if other != name and top > support_top and footprints_overlap(mine, pose_corners(T, odims)):
            support_top, support = top, other
    return support_top, support


def _tower_refusal(problem, state: WorldState, name: str, B: np.ndarray, support: str) -> str:
    """Why releasing `name` at B onto the block `support` would topple the stack under it, or "": every block
    down the stack must carry the blocks above it with their joint centre of mass over its top (COM_MARGIN
    inside its edges). The blocks weigh the same in the simulator, so their centre of mass is their mean."""
    poses = {n: P for n, P in state.object_poses.items() if n != name}
    centres = [B[:3, 3], poses[support][:3, 3]]
    current, seen = support, {support}
    while (below := block_under(problem, poses, current)) is not None and below not in seen:
        com = np.eye(4)
        com[:3, 3] = np.mean(centres, axis=0)
        if not com_over(com, poses[below], problem.block(below).dims):
            d = float(np.linalg.norm(com[:2, 3] - poses[below][:2, 3]))
            return (f"{name} released on {support}: the {len(centres)} blocks above {below} would have their centre "
                    f"of mass {100*d:.1f} cm off its centre ({100*COM_MARGIN:.0f} cm inside its edge at most); "
                    "the stack topples")
        centres.append(poses[below][:3, 3])
        seen.add(below)
        current = below
    return ""


def com_over(B: np.ndarray, T: np.ndarray, support_size, margin: float = COM_MARGIN) -> bool:
    """Whether the centre of a block at pose B lies over the top face of the block at T, `margin`
    inside its edges (measured along T's own axes); `support_size` a cube's edge or a box's dims."""
    d = T[:2, :2].T @ (B[:2, 3] - T[:2, 3])
    half = np.broadcast_to(np.asarray(support_size, float), (3,))[:2] / 2
    return bool((np.abs(d) <= half - margin).all())
