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
        for part in (self.proposer, self.scorer):
            check = getattr(part, "check_problem", None)
            if callable(check):
                check(problem)
