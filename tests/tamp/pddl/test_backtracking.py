"""The PDDL search's refinement backtracks: when the first binding of step 1 makes step 2 impossible, step 1
takes its next proposal within the same skeleton (instead of the skeleton being given up), and what a step's
proposals refined to is kept per continuous state, so the new history is not confused with the failed one
(same symbols). Same seed, same plan."""
from dataclasses import replace

import numpy as np

from tamp.plan import Refinement
from tamp.search import SearchConfig
from tamp.solver import verify_plan
from tests.tamp.pddl.test_focused import focused, needs_pddl


class FirstBindingBlocksTheNext:
    """The real refiner, except that the option after `first` cannot be refined from the state the first
    accepted refinement of `first` ends in (step 1's first binding makes step 2 impossible)."""

    def __init__(self, inner, first, second) -> None:
        from tamp.pddl.focused import state_key

        self.inner, self.first, self.second, self.key = inner, first, second, state_key
        self.poisoned: bytes | None = None
        self.first_accepted = 0
        self.rejected = 0

    def refine(self, state, action, proposal):
        if action == self.second and self.poisoned is not None and self.key(state) == self.poisoned:
            self.rejected += 1
            return Refinement(False, "step 1's first binding left no way to do this (the test)")
        ref = self.inner.refine(state, action, proposal)
        if action == self.first and ref.ok:
            self.first_accepted += 1
            if self.poisoned is None:
                self.poisoned = self.key(ref.end_state)
        return ref


def test_states_with_the_same_symbols_but_other_poses_are_other_keys(stack_world):
    from tamp.pddl.focused import state_key

    state = stack_world.initial_state()
    name = sorted(state.object_poses)[0]
    moved = {**state.object_poses, name: state.object_poses[name] @ np.diag([1.0, 1.0, 1.0, 1.0])}
    moved[name] = moved[name].copy()
    moved[name][0, 3] += 0.01  # one centimetre along x: the same symbolic state
    other = replace(state, object_poses=moved)
    assert state_key(state) == state_key(replace(state, object_poses=dict(state.object_poses)))
    assert state_key(other) != state_key(state)


@needs_pddl
def test_a_later_step_that_fails_backtracks_to_the_earlier_steps_next_proposal(stack_problem, stack_world):
    search, plan, _ = focused(stack_world, lambda inner: inner)
    assert plan is not None and len(plan.options) >= 2
    first, second = plan.options[0], plan.options[1]
    unpoisoned, tried = search.skeletons[-1].options, len(search.skeletons)

    runs = []
    for _ in range(2):
        refiners = []

        def wrap(inner):
            refiners.append(FirstBindingBlocksTheNext(inner, first, second))
            return refiners[-1]

        search, plan, stats = focused(stack_world, wrap)
        runs.append(plan)
        refiner = refiners[0]
        assert plan is not None
        # the same skeleton was refined in full (no skeleton more than without the poison): step 1 went back to
        # its next proposal, and step 2 refined from where that one left the world
        assert search.skeletons[-1].options == unpoisoned and search.skeletons[-1].failed_at is None
        assert len(search.skeletons) == tried and search.backtracks >= 1
        assert refiner.rejected == SearchConfig.k  # one round of step 2's proposals from the poisoned state only
        assert refiner.first_accepted >= 2
        ok, reason, _, _ = verify_plan(stack_problem, stack_world, stack_world.initial_state(), plan, "kinematic")
        assert ok, reason
    a, b = runs  # same seed, same plan
    assert a.options == b.options and all(np.allclose(x.goal, y.goal) for x, y in zip(a.steps, b.steps))
