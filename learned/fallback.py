"""The rule for options the learned weights were never trained on: the true-pose sampler proposes their goals.

A prompted stacking model knows blocks by their colour, and places on blocks; a goal on the table (`on: [red,
table]`), an `at_pose` goal or a blocks world's surfaces ask for a place on a surface, which no shipped model
was trained on. Rather than refuse such a problem, the learned sampler plans every option it can and the
domain's geometric sampler proposes the rest, and one line on stderr says which objects that was.
"""
from __future__ import annotations

import sys
from typing import Any

from tamp.composite import CoverSampler
from tamp.registry import domain_of


def plan_sampler(sampler: Any, problem: Any, seed: int = 0) -> Any:
    """`sampler` itself when it can imagine every option of `problem`; else a CoverSampler that hands the
    options on `untrained_objects` to the domain's "geometric" sampler (with a note on stderr).
    A domain without a geometric sampler keeps the learned one alone (those options get no proposals)."""
    untrained = sampler.untrained_objects(problem)
    geometric = domain_of(problem).samplers.get("geometric")
    if not untrained or geometric is None:
        return sampler
    print(f"note: the learned weights ({sampler.source}) were not trained on placing on "
          f"{', '.join(untrained)}: those options' goals come from the true-pose sampler (--sampler geometric), "
          "the rest from the network", file=sys.stderr)
    return CoverSampler(sampler, geometric(seed), covers=sampler.can_propose)
