"""Plan value objects: time-parameterized trajectories, labelled steps, plans and search statistics."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .options import Action


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Joint samples q[i] (6,) at times t[i] (s), starting at 0."""

    t: np.ndarray
    q: np.ndarray

    @staticmethod
    def hold(q: np.ndarray, duration: float) -> "Trajectory":
        """Stand still at q for `duration` seconds (gripper open/close)."""
        return Trajectory(np.array([0.0, duration]), np.array([q, q], float))

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0


@dataclass(frozen=True, eq=False)
class PlanStep:
    """One labelled sub-action: its goal TCP pose, the gripper opening after it, its motion."""

    action: Action
    label: str
    goal: np.ndarray
    gripper: float
    trajectory: Trajectory


@dataclass(frozen=True, eq=False)
class Plan:
    """A sequence of options refined into sub-action steps."""

    options: tuple[Action, ...]
    steps: tuple[PlanStep, ...]

    @property
    def duration(self) -> float:
        return sum(s.trajectory.duration for s in self.steps)


@dataclass
class SearchStats:
    """Counters of the JSON contract's `stats`."""

    plan_time_s: float = 0.0
    mcts_iterations: int = 0
    sampler_calls: int = 0
    ik_calls: int = 0
    motion_calls: int = 0
    motion_time_s: float = 0.0
    infeasible_proposals: int = 0
    proposals_checked: int = 0

    def as_dict(self) -> dict:
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True, eq=False)
class SolveResult:
    """What `solve` returns: the plan (if any), whether its execution was verified, and why not."""

    problem: str
    seed: int
    sampler: str
    solved: bool
    success: bool
    plan: Plan | None
    stats: SearchStats
    reason: str = ""
    frames: list = field(default_factory=list)  # (t, WorldState) of the executed plan, for viz
