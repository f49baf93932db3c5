"""Plug any GoalSampler into other planners: OMPL goals from proposals, PDDLStream-style
streams, and a minimal greedy task planner written against the protocol alone."""
from __future__ import annotations

from typing import Any, Callable, Iterator

import numpy as np

from . import protocol
from .protocol import Action, GoalProposal, GoalSampler, Truth
from .state import Observation


def goal_configurations(proposals: list[GoalProposal], ik: Callable[[np.ndarray], list[np.ndarray]],
                        is_valid: Callable[[np.ndarray], bool]) -> list[tuple[np.ndarray, GoalProposal]]:
    """Every valid IK solution of every proposal, best-scored proposal first."""
    out = []
    for p in sorted(proposals, key=lambda p: -p.score):
        out += [(q, p) for q in ik(p.pose) if is_valid(q)]
    return out


def ompl_goal_states(si, proposals: list[GoalProposal], ik: Callable[[np.ndarray], list[np.ndarray]],
                     is_valid: Callable[[np.ndarray], bool]):
    """An `ompl.base.GoalStates` holding the valid IK solutions of the proposals (a plain OMPL
    user's goal from learned proposals); raises ValueError when none is valid."""
    from ompl import base as ob

    goal = ob.GoalStates(si)
    configs = goal_configurations(proposals, ik, is_valid)
    if not configs:
        raise ValueError(f"none of the {len(proposals)} proposals has a valid IK solution")
    for q, _ in configs:
        st = si.allocState()
        st[0:6] = [float(v) for v in q]
        goal.addState(st)
    return goal


def goal_stream(sampler: GoalSampler, k: int = 4, batches: int | None = None
                ) -> Callable[..., Iterator[GoalProposal]]:
    """A PDDLStream-style stream function: stream(obs, action, truth=None) yields proposals, best
    first, asking the sampler for `k` more each time the consumer wants more (at most `batches`
    times). `truth` reaches only samplers that declare `needs_truth` (the non-learned baselines)."""

    def stream(obs: Observation, action: Action, truth: Truth | None = None) -> Iterator[GoalProposal]:
        n = 0
        while batches is None or n < batches:
            n += 1
            for p in sorted(protocol.propose(sampler, obs, action, k, truth, skip=(n - 1) * k), key=lambda p: -p.score):
                yield p

    return stream


def greedy_plan(sampler: GoalSampler, observe: Callable[[Any], Observation],
                feasible: Callable[[Action, GoalProposal], bool], symbolic: Any,
                legal_actions: Callable[[Any], list[Action]], apply: Callable[[Any, Action], Any],
                goal_reached: Callable[[Any], bool], k: int = 4, max_steps: int = 8,
                truth: Callable[[Any], Truth] | None = None) -> list[tuple[Action, GoalProposal]] | None:
    """A task plan by the protocol alone: at each step take the legal option with the highest
    prior whose best proposal `feasible` accepts. The task model comes as plain callables
    (`legal_actions(s)`, `apply(s, a)`, `goal_reached(s)`, e.g. a domain's); `observe` gives the
    sampler's view of a symbolic state (for instance by rendering the world) and `truth` its `Truth`
    for samplers that declare `needs_truth`; no MCTS."""
    plan = []
    for _ in range(max_steps):
        if goal_reached(symbolic):
            return plan
        obs = observe(symbolic)
        prior = sampler.prior(obs)
        for action in sorted(legal_actions(symbolic), key=lambda a: -prior.get(a, 0.0)):
            ok = next((p for p in sorted(protocol.propose(sampler, obs, action, k, lambda: truth(symbolic)),
                                         key=lambda p: -p.score)
                       if feasible(action, p)), None)
            if ok is not None:
                plan.append((action, ok))
                symbolic = apply(symbolic, action)
                break
        else:
            return None
    return plan if goal_reached(symbolic) else None
