"""The physics verdict of a stacking run: toppled, off its target, pushed, the goal, the arm clear."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from .execute import clear_of_blocks  # the arm ends clear of the blocks under it, as the kinematic check says
from ...state import WorldState
from .facts import pose_goal_errors, symbolic_state
from .options import goal_reached

from .sim_build import TOPPLE_DEG


def _tilt_deg(R: np.ndarray, cube: bool = True) -> float:
    """Angle between world z and the cube's nearest face normal (a cube has no preferred up face; a box's
    is its own z axis)."""
    up = np.abs(R[2, :]).max() if cube else R[2, 2]
    return float(np.degrees(np.arccos(np.clip(up, -1.0, 1.0))))


def upright(P: np.ndarray) -> np.ndarray:
    """A cube's pose re-expressed with the body axis nearest world z as its z axis (a cube has no
    preferred up face), so a toppled block reads as a block standing on its new face."""
    R = np.asarray(P)[:3, :3]
    k = int(np.argmax(np.abs(R[2, :])))
    z = R[:, k] * np.sign(R[2, k])
    x = R[:, (k + 1) % 3]
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    out = np.array(P, float)
    out[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    return out


def verdict(problem, plan, poses, X_tcp, placed, start_poses) -> str:
    world = SimpleNamespace(problem=problem)
    sym = symbolic_state(world, WorldState(q=np.zeros(0), object_poses=poses))
    for name, P in poses.items():
        tilt = _tilt_deg(P[:3, :3], problem.block(name).is_cube)
        if tilt > TOPPLE_DEG:
            where = f" off {placed[name]}" if name in placed else ""
            return f"{name} toppled{where} (tilted {tilt:.0f} deg)"
    for name, target in placed.items():
        if sym.rests_on(name) != target and (name, target) not in sym.on:
            if target not in poses:
                return f"{name} is not standing on {target}"
            d = float(np.linalg.norm(poses[name][:2, 3] - poses[target][:2, 3]))
            how = "toppled off" if poses[name][2, 3] < poses[target][2, 3] + 0.04 else "is not standing on"
            return f"{name} {how} {target} (it rests {100*d:.1f} cm off its centre)"
    for name, P in poses.items():
        if name not in placed and sym.below(name) is None:
            moved = float(np.linalg.norm(P[:3, 3] - np.asarray(start_poses[name])[:3, 3]))
            if moved > 0.02 and name not in [s.action.block for s in plan.steps]:
                return f"{name} was pushed {100*moved:.1f} cm"
    if not goal_reached(sym, problem.goal):
        why = pose_goal_errors(problem, poses)
        return "the goal does not hold in physics" + (f" ({why})" if why else "")
    if not clear_of_blocks(X_tcp, poses, problem):
        return "goal holds but the arm is not back clear of the blocks"
    return ""
