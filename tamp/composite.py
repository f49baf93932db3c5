"""A sampler made of two: the proposals of one, the prior and value of another.

    CompositeSampler(GeometricGoalSampler(), HeuristicScorer())     # the strong true-pose baseline
    CompositeSampler(GeometricGoalSampler(), learned_sampler)       # the ablation: learned prior/value only

It tells the search what each part needs (images, the truth for proposals, the truth for the prior and
value: `tamp.protocol`) and hands each call to its part, so any proposer pairs with any scorer.
"""
from __future__ import annotations

from typing import Any

from . import protocol
from .protocol import GoalProposal, Truth
from .state import Observation


def check_parts(parts, problem: Any) -> None:
    """Let each part of a sampler made of parts refuse the problem (its optional `check_problem`)."""
    for part in parts:
        check = getattr(part, "check_problem", None)
        if callable(check):
            check(problem)


class CompositeSampler:
    """`propose` from `proposer`; `prior` and `value` from `scorer`."""

    def __init__(self, proposer: Any, scorer: Any) -> None:
        self.proposer, self.scorer = proposer, scorer
        self.needs_image = getattr(proposer, "needs_image", True) or getattr(scorer, "needs_image", True)
        self.needs_truth = getattr(proposer, "needs_truth", False)
        self.ranked = getattr(proposer, "ranked", False)
        self.ranks_with_truth = getattr(scorer, "ranks_with_truth", False)
        if not callable(getattr(proposer, "propose_many", None)):
            self.propose_many = None  # the search then asks option by option, as it would the proposer

    def propose(self, obs: Observation, action: Any, k: int, truth: Truth | None = None,
                skip: int = 0) -> list[GoalProposal]:
        return protocol.propose(self.proposer, obs, action, k, truth, skip)

    def propose_many(self, obs: Observation, actions: list, k: int,
                     truth: Truth | None = None) -> dict[Any, list[GoalProposal]]:
        return protocol.propose_all(self.proposer, obs, actions, k, truth)

    def prior(self, obs: Observation, truth: Truth | None = None) -> dict[Any, float]:
        return protocol.prior(self.scorer, obs, truth)

    def value(self, obs: Observation, truth: Truth | None = None) -> float:
        return protocol.value(self.scorer, obs, truth)

    def check_problem(self, problem: Any) -> None:
        """Either part may refuse the problem (the learned sampler: objects its weights do not know)."""
        check_parts((self.proposer, self.scorer), problem)


class CoverSampler:
    """A sampler that proposes for the options it can, and hands the rest to another.

        CoverSampler(learned, GeometricGoalSampler(), covers=learned.can_propose)

    `propose` asks `primary` for an option `covers(option)` accepts and `fallback` for any other (a learned
    model never trained on placing on a surface leaves those places to the true-pose sampler); `prior` and
    `value` are the primary's. The fallback alone is handed the truth where it declares `needs_truth`: the
    primary still never sees the scene. `fallback_options` counts the options the fallback served.
    """

    def __init__(self, primary: Any, fallback: Any, covers: Any) -> None:
        self.primary, self.fallback, self.covers = primary, fallback, covers
        self.name = getattr(primary, "name", type(primary).__name__)
        self.needs_image = getattr(primary, "needs_image", True) or getattr(fallback, "needs_image", True)
        self.needs_truth = getattr(fallback, "needs_truth", False)
        self.ranked = getattr(primary, "ranked", False)
        self.fallback_options: set = set()

    def propose(self, obs: Observation, action: Any, k: int, truth: Truth | None = None,
                skip: int = 0) -> list[GoalProposal]:
        if self.covers(action):
            return protocol.propose(self.primary, obs, action, k, truth, skip)
        self.fallback_options.add(action)
        return protocol.propose(self.fallback, obs, action, k, truth)

    def propose_many(self, obs: Observation, actions: list, k: int,
                     truth: Truth | None = None) -> dict[Any, list[GoalProposal]]:
        mine = [a for a in actions if self.covers(a)]
        out = protocol.propose_all(self.primary, obs, mine, k, truth) if mine else {}
        for a in actions:
            if a not in out:
                out[a] = self.propose(obs, a, k, truth)
        return {a: out[a] for a in actions}

    def prior(self, obs: Observation) -> dict[Any, float]:
        return protocol.prior(self.primary, obs, None)

    def value(self, obs: Observation) -> float:
        return protocol.value(self.primary, obs, None)

    def check_problem(self, problem: Any) -> None:
        """Either part may refuse the problem."""
        check_parts((self.primary, self.fallback), problem)

    def __getattr__(self, name: str) -> Any:  # the primary's own calls (scene_differences, source, imagine, ...)
        if name in ("primary", "fallback", "covers"):
            raise AttributeError(name)
        return getattr(self.primary, name)
