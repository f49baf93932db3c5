"""What a planner of your own needs, for any domain, from one public object: `PlanningKit`.

    from tamp.planning import PlanningKit
    kit = PlanningKit(load_problem("stack_obstacle", seed=3))
    state = kit.initial_state()
    obs = kit.observe(state)                         # what a robot has: image, robot state, previous label
    for option in kit.legal_options(state):          # the task model's options legal in this state
        proposals = protocol.propose(sampler, obs, option, 4, kit.truth(state))
        refinement = kit.refine(state, option, proposals[0])   # motions, or why not (.reason, .kind)
    kit.collision_free(q, state)                     # a held object counts as part of the robot
    result = kit.execute(start, [option, ...], [refinement, ...])   # the plan run by the execution check

Everything goes through the problem's domain record (tamp.domains), so the same planner runs on the
stacking and the navigation domain without importing either.
"""
from __future__ import annotations

from typing import Any, Sequence

from .registry import Domain, domain_of
from .motion import seed_planning
from .plan import ExecutionResult, Plan, Refinement, SearchStats
from .protocol import GoalProposal, Truth
from .search import SearchConfig
from .state import Observation, WorldState


class PlanningKit:
    """A problem's world, task model, option refiner and execution check behind plain methods."""

    def __init__(self, problem: Any, world: Any = None, seed: int = 0,
                 motion_max_checks: int = SearchConfig.motion_max_checks) -> None:
        """The kit of `problem` (from `tamp.load_problem`): its domain's world (built here unless `world` is
        given), task model and option refiner. `seed` seeds the motion planner (same seed, same refinements);
        `motion_max_checks` is each motion query's counted budget of validity checks."""
        self.problem = problem
        self.domain: Domain = domain_of(problem)
        seed_planning(seed)
        self.world = world if world is not None else self.domain.make_world(problem)
        self.stats = SearchStats()  # what the refiner spent (motion and IK calls, motion time)
        self._refiner = self.domain.make_refiner(self.world, self.stats, seed, motion_max_checks)

    # -- the task model ----------------------------------------------------------------------------
    def initial_state(self) -> WorldState:
        """The problem's start: the robot at its start configuration, every object where the problem puts it."""
        return self.world.initial_state()

    def symbolic(self, state: WorldState) -> Any:
        """The symbolic state the task model reads off a world state."""
        return self.domain.symbolic_state(self.world, state)

    def legal_options(self, state: WorldState) -> list:
        """The options whose preconditions hold in `state`."""
        return list(self.domain.legal_actions(self.symbolic(state)))

    def goal_reached(self, state: WorldState) -> bool:
        """Whether the problem's goal holds in `state` (read off its symbolic state, poses included)."""
        return bool(self.domain.goal_reached(self.symbolic(state), self.problem.goal))

    def goal_progress(self, state: WorldState) -> float:
        """How much of the goal holds, in [0, 1] (a search heuristic)."""
        return float(self.domain.goal_progress(self.symbolic(state), self.problem.goal))

    def option(self, text: str) -> Any:
        """An option from its printed form, e.g. "pick(red)" or "place(red,on=blue)"."""
        if self.domain.parse_option is None:
            raise ValueError(f"the {self.domain.name!r} domain cannot read options from text")
        return self.domain.parse_option(text)

    # -- what a sampler sees ------------------------------------------------------------------------
    def observe(self, state: WorldState, prev_label: str = "none", image: bool = True) -> Observation:
        """The sampler's view of a state: camera image (unless image=False) and the robot's own state."""
        return self.domain.sampler_observation(self.world, state, prev_label=prev_label, image=image)

    def truth(self, state: WorldState) -> Truth:
        """The true scene, for baselines that declare `needs_truth` (never handed to the learned sampler)."""
        return Truth(state, self.symbolic(state), self.problem)

    # -- geometry ------------------------------------------------------------------------------------
    def collision_free(self, q: Any, state: WorldState) -> bool:
        """Whether the robot at q is free of collisions in `state` (a held object moves with it)."""
        return bool(self.world.collision_free(q, state))

    def refine(self, state: WorldState, option: Any, proposal: GoalProposal) -> Refinement:
        """The option's motions to the proposal's goal (`.steps`, `.end_state`), or why not (`.reason`, `.kind`)."""
        return self._refiner.refine(state, option, proposal)

    def execute(self, start: WorldState, options: Sequence[Any], refinements: Sequence[Refinement]) -> ExecutionResult:
        """Time the refined options' steps and run them through the domain's execution check."""
        return self.domain.execute(self.world, start, self.plan(options, refinements))

    def plan(self, options: Sequence[Any], refinements: Sequence[Refinement]) -> Plan:
        """The timed Plan of refined options (what `tamp.solver.verify_plan` and the viewers take)."""
        return Plan(tuple(options), tuple(self.domain.timed(s, self.world) for r in refinements for s in r.steps))
