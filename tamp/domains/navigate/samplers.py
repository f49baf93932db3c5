"""Non-learned goal samplers of investigate(object): the geometric baseline (true object poses) and a
uniform one (no object knowledge). Proposals are base poses (4x4) with gripper 0."""
from __future__ import annotations

import math

import numpy as np

from ...protocol import GoalProposal, Truth
from ...state import Observation, WorldState
from .task import pose6, pose_of_q, standoff_q, wrap

ANGLE_STEP = math.radians(30.0)


def _no_preference(obs: Observation) -> dict:
    """No prior: the planner spreads it uniformly over the legal options."""
    return {}


class GeometricNavSampler:
    """Standoff poses of the true object (`truth.state`): first straight on from where the robot is, then
    fanning out by 30 degrees either side; beyond one full circle, random bearings."""

    needs_image = False
    needs_truth = True

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def propose(self, obs: Observation, action, k: int, *, truth: Truth) -> list[GoalProposal]:
        O = truth.state.object_poses[action.target]
        q = obs.q
        direct = math.atan2(q[1] - O[1, 3], q[0] - O[0, 3])
        out = []
        n_ring = int(round(2 * math.pi / ANGLE_STEP))
        for i in range(k):
            if i < n_ring:
                m = (i + 1) // 2 * (1 if i % 2 else -1)
                bearing = wrap(direct + m * ANGLE_STEP)
            else:
                bearing = float(self.rng.uniform(-math.pi, math.pi))
            out.append(GoalProposal(pose=pose_of_q(standoff_q(truth.problem, action.target, bearing)), gripper=0.0,
                                    score=1.0 / (1 + i)))
        return out

    def prior(self, obs: Observation) -> dict:
        return _no_preference(obs)

    def value(self, obs: Observation) -> float:
        return 0.5


class UniformNavSampler:
    """Weak baseline: base poses uniform over the yard (its size from `truth.problem`), any heading."""

    needs_image = False
    needs_truth = True

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def propose(self, obs: Observation, action, k: int, *, truth: Truth) -> list[GoalProposal]:
        hx, hy = truth.problem.yard[0] / 2, truth.problem.yard[1] / 2
        lx, ly = -hx, -hy
        out = []
        for _ in range(k):
            q = np.array([self.rng.uniform(lx, hx), self.rng.uniform(ly, hy), self.rng.uniform(-math.pi, math.pi)])
            out.append(GoalProposal(pose=pose_of_q(q), gripper=0.0, score=1.0 / k))
        return out

    def prior(self, obs: Observation) -> dict:
        return _no_preference(obs)

    def value(self, obs: Observation) -> float:
        return 0.5


def sampler_observation(world, state: WorldState, prev_label: str = "none", image: bool = True) -> Observation:
    """What a planner hands a sampler: the overhead image (skipped with image=False), the robot's pose (ee_pose:
    its six numbers, `task.pose6`; q: x, y, yaw) and previous label; nothing of the scene (baselines get it as
    `Truth`)."""
    return Observation(world.render(state) if image else None, pose6(state.q), None, np.array(state.q),
                       prev_label=prev_label)
