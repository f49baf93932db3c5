"""The navigation demonstrator: investigates uniformly random objects (a random legal path through the
options) until it reaches the goal object, driving to one of the geometric sampler's standoff
poses and executing blind with execution noise.

Failures come from the world: the noisy final approach touches an object or clutter (contact),
the robot ends outside the standoff tolerances (missed), no path exists (planning), or time out.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import motion
from ...datagen.records import Frame, Trial
from ...protocol import Truth
from .motion import path_length, plan_base_path
from .samplers import GeometricNavSampler, sampler_observation
from .skills import SPEED
from .task import at_standoff, goal_reached, legal_actions, q_of_pose, symbolic_state, wrap

NOISE_BLEND_M = 1.0  # m: the execution error builds up over the last metre of the path


@dataclass(frozen=True)
class NavExpertConfig:
    """Execution noise of the expert and its limits."""

    xy_noise: float = 0.15  # m, uniform +-, on the final pose
    yaw_noise: float = 0.15  # rad, uniform +-
    proposals: int = 4  # geometric proposals drawn per option; one with a free goal pose is picked at random
    max_options: int = 3
    trial_time_limit_s: float = 60.0  # s of executed driving a trial may take


class _Failed(Exception):
    def __init__(self, kind: str, reason: str) -> None:
        super().__init__(reason)
        self.kind = kind


def noisy_path(waypoints: np.ndarray, rng: np.random.Generator, cfg: NavExpertConfig) -> np.ndarray:
    """The path the base really drives: the planned one, bent over its last metre towards an end pose
    off by uniform noise in x, y and yaw."""
    offset = np.zeros(3)
    offset[:2] = rng.uniform(-cfg.xy_noise, cfg.xy_noise, 2)
    offset[2] = rng.uniform(-cfg.yaw_noise, cfg.yaw_noise)
    return bent_path(waypoints, offset)


def bent_path(waypoints: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The path bent over its last NOISE_BLEND_M towards an end pose off by `offset` (3,: x, y, yaw)."""
    w = np.array(waypoints, float)
    back = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w[::-1, :2], axis=0), axis=1))])[::-1]
    blend = np.clip(1.0 - back / NOISE_BLEND_M, 0.0, 1.0)
    w = w + blend[:, None] * offset
    w[:, 2] = [wrap(a) for a in w[:, 2]]
    return w


class NavExpert:
    """Runs trials of one navigation problem file; each trial is seeded and self-contained."""

    def __init__(self, problem_loader, cfg: NavExpertConfig | None = None) -> None:
        self.load = problem_loader
        self.cfg = cfg or NavExpertConfig()

    def run(self, seed: int) -> Trial:
        """One trial from the yard sampled with `seed`."""
        from .world import NavWorld

        problem = self.load(seed)
        world = NavWorld(problem)
        motion.seed_planning(seed)
        rng = np.random.default_rng(seed)
        sampler = GeometricNavSampler(seed=seed)
        trial = Trial(seed=seed, object_rgba={o.name: tuple(o.color) for o in problem.objects})
        state = world.initial_state()
        trial.observations.append((world.observe(state), state))
        prev = "none"
        try:
            for _ in range(self.cfg.max_options):
                sym = symbolic_state(world, state)
                if goal_reached(sym, problem.goal):
                    trial.success = True
                    break
                acts = legal_actions(sym)
                action = acts[rng.integers(len(acts))]
                props = sampler.propose(sampler_observation(world, state, image=False), action, self.cfg.proposals,
                                        truth=Truth(state, sym, world.problem))
                free = [p for p in props if world.in_bounds(q_of_pose(p.pose))
                        and world.collision_free(q_of_pose(p.pose))] or props
                goal = free[rng.integers(len(free))].pose
                state = self._drive(world, state, action, goal, prev, trial, rng)
                prev = action.labels()[0]
            else:
                if goal_reached(symbolic_state(world, state), problem.goal):
                    trial.success = True
                else:
                    trial.failure, trial.reason = "planning", "goal not reached within the option budget"
        except _Failed as f:
            trial.failure, trial.reason = f.kind, str(f)
        return trial

    def _drive(self, world, state, action, X_goal, prev, trial, rng):
        label = action.labels()[0]
        start = len(trial.observations) - 1

        def record(s) -> None:
            trial.observations.append((world.observe(s), s))
            trial.frames.append(Frame(label, prev, start, len(trial.observations) - 1, (action.target,)))

        goal = q_of_pose(X_goal)
        try:
            planned = plan_base_path(world, np.array(state.q), goal)
        except motion.MotionError as err:
            record(state)
            raise _Failed("planning", f"{label}: {err}") from None
        driven = noisy_path(planned, rng, self.cfg)
        trial.duration_s += path_length(driven) / SPEED
        for i in range(1, len(driven)):
            if not world.in_bounds(driven[i]) or not world.edge_collision_free(driven[i - 1], driven[i]):
                s = state.with_q(driven[i - 1])
                record(s)
                raise _Failed("contact", f"{label}: the noisy approach touches "
                              f"{', '.join(world.colliders(driven[i])) or 'the yard edge'}")
        state = state.with_q(driven[-1])
        record(state)
        if trial.duration_s > self.cfg.trial_time_limit_s:
            raise _Failed("time_out", f"time out after {trial.duration_s:.1f} s")
        if not at_standoff(world.problem, action.target, state.q):
            raise _Failed("missed", f"{label}: ended outside the standoff tolerances of {action.target}")
        return state
