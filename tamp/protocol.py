"""The `GoalSampler` protocol the planner knows, and the `GoalProposal` value it returns.

A sampler proposes, for a high-level action, the k most likely *key goals* of the action (a robot
pose as a 4x4 matrix, and the gripper opening after it), ranks actions (`prior`) and estimates how
likely the task is to succeed from an observation (`value`, in [0, 1]). Any object with these
three methods plugs into the search; nothing else about it is assumed. A sampler may also have
`check_problem(problem)`, which `tamp.solve.solve` calls before planning, to refuse a problem it
cannot serve (raising `tamp.cli.UserError`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .state import Observation

Action = Any  # a domain's option value (hashable, with .labels())


@dataclass(frozen=True, eq=False)
class GoalProposal:
    """One imagined goal of an action: TCP pose (4x4), gripper opening after it, a score."""

    pose: np.ndarray
    gripper: float
    score: float
    image: np.ndarray | None = None  # the imagined goal image, if the sampler makes one


@runtime_checkable
class GoalSampler(Protocol):
    """What the planner needs from a sampler; any object with these methods plugs in."""

    def propose(self, obs: Observation, action: Action, k: int) -> list[GoalProposal]: ...

    def prior(self, obs: Observation) -> dict[Action, float]: ...

    def value(self, obs: Observation) -> float: ...
