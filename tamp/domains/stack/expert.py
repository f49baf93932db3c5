"""The demonstrating expert: a random legal path through the option graph (uniform, or biased
towards the options that make goal progress), goals from the geometric sampler, motions from the
planner, executed blind with execution noise.

Failures arise from the world, never by fiat: the noisy descent puts a finger on a neighbouring
block or the obstacle (contact), the pads miss the block (grasp), a block released off its
target's centre falls (drop), or the clock runs out (time out). The trial ends at the first one.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from ... import arm, motion
from ...datagen.records import Frame, Trial
from ...protocol import Truth
from ...state import Observation, WorldState
from . import contact as physics
from . import facts
from ...heuristic import HeuristicScorer
from .options import (Action, carry_limit, apply, goal_progress, goal_reached, goal_text, label_vocabulary,
                      legal_actions)
from .refine import GRIPPER_TIME_S, PICK_ALIGN_UP, PICK_LIFT_UP, PLACE_ALIGN_UP, PLACE_DONE_UP, raised
from .samplers import GeometricGoalSampler, open_width, sampler_observation
from .world import World

_SCORER = HeuristicScorer()
NOMINAL_SPEED = 0.8  # rad/s: joint-space speed used to clock the trial (time-out rule)


@dataclass(frozen=True)
class ExpertConfig:
    """Execution noise of the expert and its limits."""

    goal_xy_noise: float = 0.018  # m, uniform +-, on the TCP at the end of each descent
    goal_yaw_noise: float = 0.18  # rad, uniform +-
    place_xy_noise: float | None = None  # m, for the add_to_stack descent (None: goal_xy_noise)
    proposals: int = 4  # geometric proposals drawn per option; one is picked at random
    max_options: int = 8
    trial_time_limit_s: float = 30.0  # s of executed motion a trial may take (the papers' time-out)
    goal_bias: float = 0.0  # chance per option of choosing among the options with the best goal progress
                            # within two options (else uniformly among the legal ones): a uniform walk
                            # almost never builds a drawn `on` pair or tower, so their demonstrations need it


# The task model the goal-progress scorer reads: the domain record's own functions, named here so that the
# expert needs no import of the record (which imports this module).
_TASK = SimpleNamespace(goal_reached=goal_reached, goal_progress=goal_progress, legal_actions=legal_actions,
                        apply_option=apply)


class _Failed(Exception):
    def __init__(self, kind: str, reason: str) -> None:
        super().__init__(reason)
        self.kind = kind


def _noisy(X: np.ndarray, rng: np.random.Generator, cfg: ExpertConfig, place: bool) -> np.ndarray:
    """The pose the arm really reaches: off by execution noise in xy and yaw."""
    a = rng.uniform(-cfg.goal_yaw_noise, cfg.goal_yaw_noise)
    c, s = np.cos(a), np.sin(a)
    Y = np.array(X, float)
    Y[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ Y[:3, :3]
    xy = cfg.place_xy_noise if (place and cfg.place_xy_noise is not None) else cfg.goal_xy_noise
    Y[:2, 3] += rng.uniform(-xy, xy, 2)
    return Y


def _classify(err: Exception) -> str:
    text = str(err)
    return "contact" if ("collision" in text or "contact" in text) else "planning"


class Expert:
    """Runs trials of one problem file; each trial is seeded and self-contained."""

    def __init__(self, problem_loader, cfg: ExpertConfig | None = None) -> None:
        self.load = problem_loader  # seed -> Problem
        self.cfg = cfg or ExpertConfig()

    def run(self, seed: int) -> Trial:
        """One trial from the world sampled with `seed`."""
        problem = self.load(seed)
        world = World(problem)
        motion.seed_planning(seed)
        rng = np.random.default_rng(seed)
        sampler = GeometricGoalSampler(seed=seed)
        planner = arm.MotionPlanner(world, seed=seed)
        trial = Trial(seed=seed, object_rgba={b.name: tuple(b.color) for b in problem.blocks},
                      goal=goal_text(problem.goal))
        state = world.initial_state()
        self._observe(world, state, trial)
        prev = "none"
        try:
            for _ in range(self.cfg.max_options):
                sym = facts.symbolic_state(world, state)
                if goal_reached(sym, problem.goal):
                    trial.success = True
                    break
                action = self._choose(sym, problem.goal, rng)
                obs = sampler_observation(world, state, image=False)
                props = sampler.propose(obs, action, self.cfg.proposals, truth=Truth(state, sym, world.problem))
                goal = props[rng.integers(len(props))].pose
                state, prev = self._option(world, planner, state, action, goal, prev, trial, rng)
            else:
                trial.failure, trial.reason = "planning", "goal not reached within the option budget"
        except _Failed as f:
            trial.failure, trial.reason = f.kind, str(f)
        return trial

    # -- helpers -------------------------------------------------------------------------------
    def _choose(self, sym, goal, rng: np.random.Generator) -> Action:
        """The next option: with chance `goal_bias` one of those leading to the best goal progress
        within two options, else any legal one (one uniform draw each, so the walk stays seeded)."""
        acts = legal_actions(sym)
        biased = rng.random() < self.cfg.goal_bias
        if biased:
            score = {a: _SCORER.score(_TASK, apply(sym, a), goal, 1) for a in acts}
            top = max(score.values())
            acts = [a for a in acts if score[a] >= top - 1e-9]
        return acts[rng.integers(len(acts))]

    def _observe(self, world: World, state: WorldState, trial: Trial) -> int:
        trial.observations.append((world.observe(state), state))
        return len(trial.observations) - 1

    def _clock(self, trial: Trial, waypoints: np.ndarray) -> None:
        d = float(np.abs(np.diff(waypoints, axis=0)).max(axis=1).sum()) if len(waypoints) > 1 else 0.0
        trial.duration_s += d / NOMINAL_SPEED
        if trial.duration_s > self.cfg.trial_time_limit_s:
            raise _Failed("time_out", f"time out after {trial.duration_s:.1f} s")

    def _move(self, world, planner, state, X, label, trial, *, free: bool) -> WorldState:
        try:
            if free:
                path = planner.plan(state.q, X, state)
            else:
                path = arm.cartesian_path(world, state.q, X, state, certify=False)
        except motion.MotionError as err:
            raise _Failed(_classify(err), f"{label}: {err}") from None
        self._clock(trial, path.waypoints)
        out = state.with_q(path.waypoints[-1])
        if out.held is not None and world.block_pose(out, out.held)[2, 3] > carry_limit(world.problem):
            raise _Failed("height", f"{label}: {out.held} above {carry_limit(world.problem):g} m")
        return out

    def _record(self, world, trial, label, prev, start_idx, state, action: Action) -> int:
        goal_idx = self._observe(world, state, trial)
        objects = (action.block,) if action.target is None else (action.block, action.target)
        trial.frames.append(Frame(label, prev, start_idx, goal_idx, objects))
        return goal_idx

    def _option(self, world, planner, state, action: Action, G, prev, trial, rng):
        labels = action.labels()
        cur = len(trial.observations) - 1

        def step(i, new_state):
            nonlocal cur, prev
            cur = self._record(world, trial, labels[i], prev, cur, new_state, action)
            prev = labels[i]
            return new_state

        def fail_at(i, f: _Failed):
            self._record(world, trial, labels[i], prev, cur, state, action)
            raise f

        if action.kind == "pick":
            plan = [("free", raised(G, PICK_ALIGN_UP)), ("noisy", G), ("grip", None), ("line_up", PICK_LIFT_UP)]
        else:
            plan = [("free", raised(G, PLACE_ALIGN_UP)), ("noisy", G), ("grip", None),
                    ("line_up", PLACE_ALIGN_UP), ("line_up", PLACE_DONE_UP - PLACE_ALIGN_UP)]
        for i, (kind, arg) in enumerate(plan):
            try:
                if kind == "free":
                    state = step(i, self._move(world, planner, state, arg, labels[i], trial, free=True))
                elif kind == "noisy":
                    state = step(i, self._move(world, planner, state, _noisy(arg, rng, self.cfg, action.kind == "place"), labels[i], trial,
                                               free=False))
                elif kind == "line_up":
                    state = step(i, self._move(world, planner, state, raised(world.fk(state.q), arg), labels[i],
                                               trial, free=False))
                else:
                    trial.duration_s += GRIPPER_TIME_S
                    out = (physics.grasp(world, state, action.block) if action.kind == "pick"
                           else physics.release(world, state, opened=open_width(world)))
                    if not out.ok:
                        kind_ = ("contact" if "stopped" in out.reason else "grasp") if action.kind == "pick" else "drop"
                        raise _Failed(kind_, f"{labels[i]}: {out.reason}")
                    state = step(i, out.state)
            except _Failed as f:
                fail_at(i, f)
        return state, prev


def vocabulary_for(problem) -> tuple[str, ...]:
    return label_vocabulary(problem.block_names, problem.surface_names)
