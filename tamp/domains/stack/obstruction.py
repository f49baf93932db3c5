"""Which movable objects stand in the way of an option (failure-informed TAMP: Srivastava et al. 2014,
PDDLStream's "unsafe" facts). A rejected grasp whose approach collides (the align pose above it, the
straight descent, the fingers closing) is tried again with nearby objects parked far away; the fewest
objects whose removal frees it are what the task model must move before the pick. A place on a block whose
every proposal the arm cannot reach (no IK where the tower would top out) names the bottom block of that
tower: it must be moved somewhere nearer before anything is placed on it."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ... import arm, motion
from ...geometry import pose_matrix
from ...plan import Refinement
from ...protocol import GoalProposal
from ...state import WorldState
from . import contact
from . import facts
from .options import Action
from .refine import PICK_ALIGN_FALLBACKS, PICK_ALIGN_UP, align_height, raised
from .world import PARK_Z

# The rules a proposal's approach fails by when something stands in its way (tamp.motion, tamp.arm, contact).
COLLISION_KINDS = frozenset({"goal_collision", "straight_line_collision", "finger_collision"})
REACH_KINDS = frozenset({"ik", "straight_line_ik"})  # ... and a place's when the arm cannot reach a pose on its way
NEAR_M = 0.25  # m: a candidate's centre lies this close (in xy) to the block's
MAX_CANDIDATES = 6  # the nearest candidates examined
MAX_PROPOSALS = 8  # the collision-rejected proposals examined (in the order they were refined: best score first)
PARK = pose_matrix((0.0, 0.0, PARK_Z))  # where a removed object is put for the test (as the world parks a held one)


def approach_clear(world, state: WorldState, block: str, G: np.ndarray) -> bool:
    """Whether a pick of `block` at grasp pose G collides with nothing in `state`: some collision-free IK
    solution of the align pose above G from which the straight descent to G is free and the fingers close on
    the block (the pick's approach as `refine` runs it, without the free motion to the align pose)."""
    up = align_height(world, G, (PICK_ALIGN_UP, *PICK_ALIGN_FALLBACKS), q_near=state.q)
    for q in world.ik(raised(G, up), q_near=state.q):
        if not world.collision_free(q, state):
            continue
        try:
            path = arm.cartesian_path(world, q, G, state, certify=False)
        except motion.MotionError:
            continue
        if contact.grasp(world, state.with_q(path.waypoints[-1]), block).ok:
            return True
    return False


def without(state: WorldState, names) -> WorldState:
    """The state with these objects parked far below the world (out of every collision query)."""
    poses = dict(state.object_poses)
    for n in names:
        poses[n] = PARK
    return replace(state, object_poses=poses, _cache={})


def candidates(world, state: WorldState, block: str) -> list[str]:
    """The movable objects that may stand in the way of picking `block`, nearest first: those within NEAR_M
    of it, not held, not the block, nor what it stands on."""
    sym = facts.symbolic_state(world, state)
    supports, below = set(), sym.below(block)
    while below is not None:
        supports.add(below)
        below = sym.below(below)
    c = state.object_poses[block][:2, 3]
    dist = {n: float(np.linalg.norm(P[:2, 3] - c)) for n, P in state.object_poses.items()
            if n not in supports and n not in (block, state.held)}
    return sorted((n for n, d in dist.items() if d <= NEAR_M), key=lambda n: (dist[n], n))[:MAX_CANDIDATES]


def obstructors(world, state: WorldState, action: Action,
                failures: list[tuple[GoalProposal, Refinement]]) -> tuple[str, ...]:
    """The fewest objects whose removal frees one of the pick's collision-rejected proposals in `state` (the
    first proposal's smallest set, a single object where one suffices), () when no removal frees any; for a
    place on a block, the bottom of its tower when the arm reached none of the proposals (`out_of_reach_base`)."""
    if action.kind != "pick":
        return out_of_reach_base(world, state, action, failures)
    tried = [p for p, ref in failures if ref.kind in COLLISION_KINDS][:MAX_PROPOSALS]
    near = candidates(world, state, action.block) if tried else []
    if not near:
        return ()
    best: list[str] | None = None
    for p in tried:
        if approach_clear(world, state, action.block, p.pose) or not approach_clear(
                world, without(state, near), action.block, p.pose):
            continue  # nothing stands in its way, or removing every candidate does not free it
        need = list(near)
        for x in reversed(near):  # the farthest first: keep only what the approach needs removed
            rest = [n for n in need if n != x]
            if approach_clear(world, without(state, rest), action.block, p.pose):
                need = rest
        if best is None or len(need) < len(best):
            best = need
        if len(best) == 1:
            break
    return tuple(best or ())


def out_of_reach_base(world, state: WorldState, action: Action,
                      failures: list[tuple[GoalProposal, Refinement]]) -> tuple[str, ...]:
    """(the bottom block of the tower the place is on,) when every rejected proposal of a place on a block failed
    for reach: where that block stands the tower tops out of reach, so it must move first; () otherwise (a place
    on a surface picks its spots within reach already)."""
    if action.kind != "place" or action.target not in state.object_poses or not failures:
        return ()
    if not all(ref.kind in REACH_KINDS for _, ref in failures):
        return ()
    sym, base = facts.symbolic_state(world, state), action.target
    while sym.below(base) is not None:
        base = sym.below(base)
    return (base,)


def learned_obstructors(world, root: WorldState, state: WorldState, action: Action,
                        failures: list[tuple[GoalProposal, Refinement]]) -> tuple[str, ...]:
    """`obstructors` as facts of the search's start: () unless every obstructor and, for a pick, the block
    picked stand where they stood at `root` (an obstruction a plan made by moving them is no fact of the start;
    a tower a plan built on an unmoved block is that block's fact)."""
    if action.kind == "pick" and not _unmoved(root, state, action.block):
        return ()
    found = obstructors(world, state, action, failures)
    return found if all(_unmoved(root, state, x) for x in found) else ()


def _unmoved(root: WorldState, state: WorldState, name: str) -> bool:
    return (name != state.held and name in root.object_poses
            and np.allclose(root.object_poses[name], state.object_poses[name], atol=1e-6))
