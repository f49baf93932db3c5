"""The rules for what the learned weights were never trained on: the true-pose sampler proposes the goals of options
they cannot imagine, and a problem with another arm than their training data's plans with a note.

A prompted stacking model knows blocks by their colour, and places on blocks; a goal on the table (`on: [red,
table]`), an `at_pose` goal or a blocks world's surfaces ask for a place on a surface, which no shipped model
was trained on. Rather than refuse such a problem, the learned sampler plans every option it can and the
domain's geometric sampler proposes the rest, and one line on stderr says which objects that was.

The network reads the tool's pose and the gripper's opening, the same numbers for any arm, and a camera image in
which the training data's arm (`ModelConfig.robot`) stands. With another arm (a Panda problem, weights trained on
the UR5's data) it still plans: one line on stderr says that its images show an arm it never saw, and the plan is
verified like any other.
"""
from __future__ import annotations

import sys
from typing import Any

from tamp.composite import CoverSampler
from tamp.registry import domain_of


def _arm_name(key: str) -> str:
    """'ur5' -> 'UR5': a shipped arm's own name, else the key as given."""
    from tamp.robot import ARMS, robot_description

    return robot_description(key).name if key.lower() in ARMS else key


def plan_sampler(sampler: Any, problem: Any, seed: int = 0) -> Any:
    """`sampler` itself when it can imagine every option of `problem`; else a CoverSampler that hands the
    options on `untrained_objects` to the domain's "geometric" sampler (with a note on stderr).
    A domain without a geometric sampler keeps the learned one alone (those options get no proposals)."""
    trained_on, arm = getattr(sampler, "trained_robot", None), getattr(problem, "robot", None)
    if isinstance(arm, str) and trained_on is not None and arm.lower() != trained_on.lower():
        print(f"note: the learned weights ({sampler.source}) were trained with the {_arm_name(trained_on)} in their "
              f"camera images; this problem's arm is the {_arm_name(arm)}: the network sees an arm it never saw (its "
              "tool-pose input is the same for any arm)", file=sys.stderr)
    untrained = sampler.untrained_objects(problem)
    geometric = domain_of(problem).samplers.get("geometric")
    if not untrained or geometric is None:
        return sampler
    print(f"note: the learned weights ({sampler.source}) were not trained on placing on "
          f"{', '.join(untrained)}: those options' goals come from the true-pose sampler (--sampler geometric), "
          "the rest from the network", file=sys.stderr)
    return CoverSampler(sampler, geometric(seed), covers=sampler.can_propose)
