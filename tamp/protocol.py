"""The `GoalSampler` protocol the planner knows, the `GoalProposal` value it returns, and `Truth`.

A sampler proposes, for a high-level action, the k most likely *key goals* of the action (a robot
pose as a 4x4 matrix, and the gripper opening after it), ranks actions (`prior`) and estimates how
likely the task is to succeed from an observation (`value`, in [0, 1]). Any object with these
three methods plugs into the search; nothing else about it is assumed. A sampler may also have
`check_problem(problem)`, which `tamp.solve.solve` calls before planning, to refuse a problem it
cannot serve (raising `tamp.cli.UserError`).

An `Observation` holds only what a robot has (image, robot state, previous label). A baseline
that reads the true scene declares ``needs_truth = True``; the planner then also passes it the
`Truth` of the state, as the named argument ``propose(obs, action, k, truth=...)``. A learned
sampler never declares it, so it cannot read the scene by accident. A baseline whose `prior` and
`value` read the scene too (a heuristic from the task model) declares ``ranks_with_truth = True`` and
gets ``prior(obs, truth=...)``, ``value(obs, truth=...)``.

A sampler may also have ``propose_many(obs, actions, k) -> {action: [GoalProposal, ...]}``, the
proposals of several options of one observation at once (the learned sampler: one batched pass);
`propose_all` uses it where it exists and asks option by option otherwise.

A sampler whose proposals are a ranking (the learned sampler's hypotheses) declares ``ranked = True``:
a planner that asks again for k more of the same option passes ``skip=`` (how many it drew before), and
gets the next-ranked k instead of the best k again. Samplers that draw afresh on every call (the
baselines) never see it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Protocol, runtime_checkable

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


@dataclass(frozen=True, eq=False)
class Truth:
    """What only the simulator knows of a state: the true world state, its symbolic (task) state and
    the problem. Handed only to samplers with ``needs_truth = True``."""

    state: Any  # WorldState
    symbolic: Any
    problem: Any


def propose(sampler: "GoalSampler", obs: Observation, action: Action, k: int,
            truth: "Truth | Callable[[], Truth]", skip: int = 0) -> list[GoalProposal]:
    """`sampler.propose(obs, action, k)`, with `truth=` for samplers that declare `needs_truth`
    (`truth` may be a callable, evaluated only for them) and `skip=` (the proposals of this option drawn
    before) for samplers that declare `ranked`."""
    extra = {"skip": skip} if skip and getattr(sampler, "ranked", False) else {}
    if getattr(sampler, "needs_truth", False):
        return sampler.propose(obs, action, k, truth=_truth(truth), **extra)
    return sampler.propose(obs, action, k, **extra)


def _truth(truth: "Truth | Callable[[], Truth]") -> Truth:
    return truth() if callable(truth) else truth


def propose_all(sampler: "GoalSampler", obs: Observation, actions: list[Action], k: int,
                truth: "Truth | Callable[[], Truth]") -> dict[Action, list[GoalProposal]]:
    """The proposals of every action in `actions`: one `sampler.propose_many` call where the sampler
    has it, else `propose` per action (in order)."""
    many = getattr(sampler, "propose_many", None)
    if callable(many):
        if getattr(sampler, "needs_truth", False):
            return many(obs, list(actions), k, truth=_truth(truth))
        return many(obs, list(actions), k)
    return {a: propose(sampler, obs, a, k, truth) for a in actions}


def prior(sampler: "GoalSampler", obs: Observation, truth: "Truth | Callable[[], Truth]") -> dict[Action, float]:
    """`sampler.prior(obs)`, with `truth=` for samplers that declare `ranks_with_truth`."""
    if getattr(sampler, "ranks_with_truth", False):
        return sampler.prior(obs, truth=_truth(truth))
    return sampler.prior(obs)


def value(sampler: "GoalSampler", obs: Observation, truth: "Truth | Callable[[], Truth]") -> float:
    """`sampler.value(obs)`, with `truth=` for samplers that declare `ranks_with_truth`."""
    if getattr(sampler, "ranks_with_truth", False):
        return float(sampler.value(obs, truth=_truth(truth)))
    return float(sampler.value(obs))


@runtime_checkable
class GoalSampler(Protocol):
    """What the planner needs from a sampler; any object with these methods plugs in."""

    def propose(self, obs: Observation, action: Action, k: int) -> list[GoalProposal]: ...

    def prior(self, obs: Observation) -> dict[Action, float]: ...

    def value(self, obs: Observation) -> float: ...
