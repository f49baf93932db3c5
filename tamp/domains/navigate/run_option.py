"""One navigation option executed with execution error, for the closed loop: the drive's timed path
bent over its last metre towards an end pose off by (dx, dy, dyaw) (the expert's noise model,
expert.bent_path), driven kinematically and checked segment by segment (inside the yard, no contact)."""
from __future__ import annotations

import numpy as np

from ...plan import OptionOutcome, PlanStep
from ...state import WorldState
from .expert import bent_path


def execute_option(world, state: WorldState, steps: tuple[PlanStep, ...], offset) -> OptionOutcome:
    """Drive the option's steps from `state` with the end-pose error `offset`; stop at the first contact."""
    dx, dy, dyaw = np.asarray(offset, float)
    frames, t0, s = [], 0.0, state
    for step in steps:
        traj = step.trajectory
        q = bent_path(traj.q, np.array([dx, dy, dyaw]))
        q[0] = s.q
        for i in range(1, len(q)):
            if not world.in_bounds(q[i]) or not world.edge_collision_free(q[i - 1], q[i]):
                what = ", ".join(world.colliders(q[i])) or "the yard edge"
                return OptionOutcome(s, f"the noisy drive touches {what} at t={t0 + traj.t[i]:.2f} s during "
                                        f"{step.label}", frames, t0 + float(traj.t[i - 1]))
            s = s.with_q(q[i])
            frames.append((t0 + float(traj.t[i]), s))
        t0 += traj.duration
    return OptionOutcome(s, "", frames, t0)
