"""PDDLStream-style focused planning with any GoalSampler: plan an optimistic skeleton with a PDDL
planner (every option assumed refinable), refine its options in order with the sampler's proposals
and the domain's refiner, check the timed plan with the domain's execution rules, and on a failure record the failed binding (that option in that symbolic
state becomes a dead end) and re-plan, until a verified plan or the budget.

Refinement backtracks: when no proposal of a later option refines, the search goes back to the option
before it and tries that option's next proposal (a different geometric history: a block put elsewhere),
depth first, up to `MAX_BACKTRACKS` per skeleton (each proposal refined counts on `max_iterations` too), before it gives up on the skeleton and blames
the deepest option that failed. What an option's proposals refined to is kept per option prefix AND the
exact continuous state it starts from (`state_key`: every pose, the arm, the grip), so two histories with
the same symbols never share a refinement.

When no proposal of an option refines, the domain's `obstructions` hook may name the objects in its way (a
block boxed in by blockers); each becomes the model's `obstructs` fact in the start of every later skeleton, so
the planner moves them first (failure-informed TAMP, as PDDLStream's "unsafe" facts).

When no skeleton avoids the recorded bindings, they are forgotten and every option gets one more
round of proposals (PDDLStream's adaptive levels), up to `SearchConfig.proposal_rounds` rounds.
Budgets are counted: refined proposals (`max_iterations`, counted in `SearchStats.iterations`, as the
greedy search does) and skeletons (`MAX_SKELETONS`); the wall-clock cap only stops, and says so.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import protocol
from ..errors import ParameterError
from ..registry import domain_of
from ..plan import Plan, PlanStep, Refinement, SearchOutcome, SearchStats
from ..protocol import GoalSampler, Truth
from ..state import WorldState
from .planner import Binding, SkeletonPlanner, SkeletonStep

MAX_SKELETONS = 200  # skeletons one search may ask the planner for
MAX_BACKTRACKS = 3  # times one skeleton's refinement may go back to an earlier option's next proposal
COST_SCALE = 2.0  # action cost = 1 + COST_SCALE * ln(p_max / p(option)) under the sampler's prior at the start
MAX_EXTRA_COST = 20


def prior_costs(prior: dict) -> dict:
    """Integer action costs from a prior over options: the likeliest option costs 1, an option e
    times less likely 1 + COST_SCALE more (capped); an empty prior gives no costs (shortest skeleton)."""
    if not prior:
        return {}
    p_max = max(prior.values())
    if p_max <= 0:
        return {}
    return {a: 1 + min(MAX_EXTRA_COST, round(COST_SCALE * math.log(p_max / max(p, p_max * 1e-9))))
            for a, p in prior.items()}


def state_key(state: WorldState) -> bytes:
    """The continuous state an option starts from, as a key (poses to 1e-6: a history that put a block
    elsewhere is another key, whatever the symbols say)."""
    gripper = None if state.gripper is None else round(float(state.gripper), 6)
    parts = [np.round(np.asarray(state.q, float), 6).tobytes(), repr(gripper).encode(), repr(state.held).encode()]
    for name in sorted(state.object_poses):
        parts += [name.encode(), np.round(np.asarray(state.object_poses[name], float), 6).tobytes()]
    if state.grasp is not None:
        parts.append(np.round(np.asarray(state.grasp, float), 6).tobytes())
    return b"|".join(parts)


@dataclass(eq=False)
class _Choices:
    """One option's proposals from one continuous state, refined lazily: `results[j]` is proposal j's
    accepted Refinement or None (it failed); proposals come in batches of k, one per round."""

    proposals: list
    results: list
    batches: int = 0
    failures: list = field(default_factory=list)  # (proposal, its rejected Refinement), in the order refined


@dataclass(frozen=True, eq=False)
class SkeletonRecord:
    """One skeleton the planner returned and how far its refinement got (None: all of it)."""

    options: tuple
    failed_at: int | None


class FocusedSearch:
    """The search interface of `tamp.search` (``search(root_state) -> Plan | None``, `stop_reason`)
    over PDDL skeletons; `skeletons` records every skeleton tried."""

    def __init__(self, world, sampler: GoalSampler, refiner, config, stats: SearchStats,
                 rng: np.random.Generator, engine: str | None = None) -> None:
        self.world, self.sampler, self.refiner, self.cfg, self.stats = world, sampler, refiner, config, stats
        self.domain = domain_of(world)
        if self.domain.pddl_model is None:
            raise ParameterError("search", f"pddl: the {self.domain.name!r} domain has no PDDL model (Domain.pddl_model)")
        self.model = self.domain.pddl_model(world.problem)
        self.engine = engine
        self.rng = rng  # unused: the planner and refinement order are deterministic; kept for the interface
        self.root = self.best = None
        self.chosen: list = []  # the found plan's (option, Refinement) pairs
        self.prev_label = "none"  # the sub-action before the search's start (a re-plan mid-task)
        self.skeletons: list[SkeletonRecord] = []
        self.bindings: list[Binding] = []  # every failed binding recorded (across levels)
        self.execution_failures = 0  # skeletons refined in full whose timed plan the execution check rejected
        self.progress = None  # optional callable(iteration, budget, best_value, stats), e.g. tamp.progress
        self.stop_reason, self.stop_detail = "budget", ""
        self.engine_error = ""  # with stop_reason "engine_error": the skeleton planner's failure
        # (option prefix, state_key of the state it starts from) -> its proposals and what each refined to
        self._cache: dict[tuple, _Choices] = {}
        self.backtracks = 0  # times a step went back to an earlier option's next proposal (all skeletons)
        self.obstructions: list[tuple[str, object]] = []  # (object, option) the search learned it stands in the way of
        self.dropped: list[tuple[str, object]] = []  # learned obstructions taken back: with them no skeleton was left
        self._last_learned: tuple | None = None  # (facts, (object, option) pairs, skeleton step) of the last _learn
        self._dead_end: tuple | None = None  # (index, option, state, _Choices): the deepest option the last
        # _refine refined every proposal of without success
        self._examined: set = set()  # (option, state_key) whose obstructions were asked for
        # id(step) -> (step, its timed copy): a cached refinement's steps are the same objects in every skeleton
        # that shares its prefix, and timing them (Toppra plus the certificate of its samples) is not cheap
        self._timed: dict[int, tuple[PlanStep, PlanStep]] = {}

    def _observe(self, state: WorldState, prev_label: str):
        return self.domain.sampler_observation(self.world, state, prev_label,
                                               image=getattr(self.sampler, "needs_image", True))

    def run(self, root_state: WorldState, prev_label: str = "none") -> SearchOutcome:
        """The search from `root_state` and what it found (`SearchOutcome`): what callers read."""
        plan = self.search(root_state, prev_label)
        return SearchOutcome.of(plan, self.chosen, self.stop_reason, self.stop_detail, self.engine_error)

    def search(self, root_state: WorldState, prev_label: str = "none") -> Plan | None:
        """The plan from `root_state`; `prev_label`: the sub-action that led there (a re-plan mid-task)."""
        start = time.perf_counter()
        self.chosen: list = []
        self.prev_label = prev_label
        sym = self.domain.symbolic_state(self.world, root_state)
        if self.domain.goal_reached(sym, self.world.problem.goal):
            return Plan((), ())
        self.stats.sampler_calls += 1
        truth = Truth(root_state, sym, self.world.problem)  # for a sampler that ranks with the truth (the heuristic)
        costs = prior_costs(protocol.prior(self.sampler, self._observe(root_state, prev_label), truth))
        planner = SkeletonPlanner(self.model, self.model.facts(sym), costs, self.engine)
        self.engine = planner.engine
        blocked: list[Binding] = []
        rounds = 1
        while True:
            if time.perf_counter() - start >= self.cfg.plan_time_limit_s:
                self.stop_reason = "wall_clock"
                break
            if self.stats.iterations >= self.cfg.max_iterations or len(self.skeletons) >= MAX_SKELETONS:
                self.stop_reason = "budget"
                break
            skeleton = planner.plan(blocked, timeout_s=max(0.1, self.cfg.plan_time_limit_s - (time.perf_counter() - start)))
            if skeleton is None and planner.timed_out:
                self.stop_reason = "wall_clock"
                break
            if skeleton is None and planner.engine_error:  # a failed engine proves nothing: say so, stop
                self.stop_reason, self.engine_error = "engine_error", planner.engine_error
                break
            if skeleton is None and self._last_learned is not None:
                self._drop_last_learned(planner, blocked)
                continue
            if skeleton is None:
                if not blocked or rounds >= self.cfg.proposal_rounds:
                    self.stop_reason = "exhausted"
                    break
                blocked, rounds = [], rounds + 1  # forget the failures, sample more per option
                self._cache.clear()
                continue
            self._last_learned = None  # a skeleton is left with them: they stay
            failed_at, refinements = self._refine(skeleton, root_state, rounds, start)
            plan = None
            if failed_at is None:
                plan, failed_at = self._executed(skeleton, refinements, root_state)
            self.skeletons.append(SkeletonRecord(tuple(s.option for s in skeleton), failed_at))
            if plan is not None:
                self.best = refinements
                self.chosen = [(s.option, r) for s, r in zip(skeleton, refinements)]
                return plan
            learned = self._learn(*self._dead_end, root_state, planner) if self._dead_end is not None else None
            explained = learned is not None
            if explained:  # kept until the next skeleton: a search left with none takes them back
                self._last_learned = (*learned, skeleton[self._dead_end[0]])
            if failed_at < 0 or (explained and self._dead_end[0] == failed_at):
                continue  # out of budget inside the refinement, or the obstruction learned records the failure
            step = skeleton[failed_at]
            blocked.append(Binding(step.before, step.action, step.args))
            self.bindings.append(blocked[-1])
        self.stop_detail = (f"{len(self.skeletons)} skeletons from {self.engine}, {len(self.bindings)} failed "
                            f"bindings ({self.execution_failures} from the execution check), {self.backtracks} backtracks, "
                            f"up to {rounds} proposal round(s) per option{self.obstruction_summary()}"
                            + (f"; {planner.inapplicable} plan(s) of {self.engine} did not apply in the model and were "
                               "dropped" if planner.inapplicable else ""))
        return None

    def _learn(self, index: int, option, state: WorldState, choices: _Choices, root: WorldState,
               planner: SkeletonPlanner) -> tuple[list, list] | None:
        """Ask the domain what stands in the way of an option no proposal refined from `state`; each new
        obstruction becomes a fact of every later skeleton's start (the option waits until it is moved).
        The (facts, (object, option) pairs) learned, if any (then they, not a failed binding, record the failure)."""
        key = (option, state_key(state))
        if self.domain.obstructions is None or self.model.obstructs is None or key in self._examined:
            return None
        self._examined.add(key)
        facts, pairs = [], []
        for name in self.domain.obstructions(self.world, root, state, option, choices.failures):
            fact = self.model.obstructs(name, option)
            if fact is not None and (name, option) not in self.obstructions + self.dropped:
                self.obstructions.append((name, option))
                planner.assume([fact])
                facts.append(fact)
                pairs.append((name, option))
        return (facts, pairs) if facts else None

    def _drop_last_learned(self, planner: SkeletonPlanner, blocked: list[Binding]) -> None:
        """No skeleton is left once the last obstructions were learned (two blocks each in the other's way, say):
        they were a wrong guess, so take them back, and record the option they explained as a failed binding."""
        facts, pairs, step = self._last_learned
        self._last_learned = None
        planner.retract(facts)
        self.obstructions = [o for o in self.obstructions if o not in pairs]
        self.dropped.extend(pairs)
        blocked.append(Binding(step.before, step.action, step.args))
        self.bindings.append(blocked[-1])

    def obstruction_summary(self) -> str:
        """'; learned 2 obstructions: x blocks pick(b), ...' ('' when none was learned)."""
        if not self.obstructions and not self.dropped:
            return ""
        dropped = (f"; {len(self.dropped)} more taken back, since with them no skeleton was left: "
                   + ", ".join(f"{name} blocks {option}" for name, option in self.dropped)) if self.dropped else ""
        n = len(self.obstructions)
        return (f"; learned {n} obstruction{'s' if n > 1 else ''}: "
                + ", ".join(f"{name} blocks {option}" for name, option in self.obstructions) + dropped)

    def _executed(self, skeleton: list[SkeletonStep], refinements: list[Refinement], root_state: WorldState
                  ) -> tuple[Plan | None, int | None]:
        """The timed plan if the domain's execution check accepts it (None, the index of the option whose
        step failed, otherwise; that option's cached refinements are dropped)."""
        plan = Plan(tuple(s.option for s in skeleton),
                    tuple(self._timed_step(st) for r in refinements for st in r.steps))
        run = self.domain.execute(self.world, root_state, plan)
        if run.success:
            return plan, None
        self.execution_failures += 1
        ends = np.cumsum([len(r.steps) for r in refinements])
        i = int(min(np.searchsorted(ends, run.steps_done, side="right"), len(skeleton) - 1))
        prefix = tuple(s.option for s in skeleton[: i + 1])
        self._cache = {k: v for k, v in self._cache.items() if k[0][: len(prefix)] != prefix}
        return None, i

    def _timed_step(self, step: PlanStep) -> PlanStep:
        """The domain's timed copy of `step`, computed once per step object."""
        hit = self._timed.get(id(step))  # the entry keeps `step` alive, so its id is not reused meanwhile
        if hit is None:
            hit = self._timed[id(step)] = (step, self.domain.timed(step, self.world))
        return hit[1]

    def _refine(self, skeleton: list[SkeletonStep], state: WorldState, rounds: int, start: float
                ) -> tuple[int | None, list[Refinement]]:
        """Refine the skeleton's options in order, backtracking: when no proposal of option i refines
        from where the earlier ones left the world, option i - 1 takes its next proposal (depth first, at
        most `MAX_BACKTRACKS` per skeleton). (None, refinements) when all are refined, else
        (index of the deepest option no proposal refined, ...) or (-1, ...) when a budget ran out first."""
        n = len(skeleton)
        states, labels = [state], [self.prev_label]
        chosen: list[int] = []  # the proposal index each refined option took
        refinements: list[Refinement] = []
        first_try, deepest, backtracks = 0, -1, 0
        self._dead_end = None
        while len(refinements) < n:
            i = len(refinements)
            found = self._next_refinement(skeleton, i, states[i], labels[i], rounds, first_try, start)
            if found is None:
                choices = self._cache[self._key(skeleton, i, states[i])]
                if i > deepest and choices.batches >= rounds and len(choices.results) == len(choices.proposals):
                    self._dead_end = (i, skeleton[i].option, states[i], choices)  # all refined (the budget may end too)
                if self._out_of_budget(start):
                    return -1, refinements
                deepest = max(deepest, i)
                if i == 0 or backtracks >= MAX_BACKTRACKS:
                    return deepest, refinements
                backtracks += 1
                self.backtracks += 1
                first_try = chosen.pop() + 1  # option i - 1's next proposal
                refinements.pop()
                states.pop()
                labels.pop()
                continue
            j, ref = found
            chosen.append(j)
            refinements.append(ref)
            states.append(ref.end_state)
            labels.append(skeleton[i].option.labels()[-1])
            first_try = 0
        return None, refinements

    def _next_refinement(self, skeleton: list[SkeletonStep], i: int, state: WorldState, label: str, rounds: int,
                         first: int, start: float) -> tuple[int, Refinement] | None:
        """(j, refinement) of option i's first proposal from index `first` on (best score first, `rounds`
        batches of k) that the refiner verifies from `state` and that ends in the symbolic state the skeleton
        expects; None when none does (or a budget ran out). Proposals already refined from this very state
        after this very prefix are not refined again."""
        step = skeleton[i]
        choices = self._cache.setdefault(self._key(skeleton, i, state), _Choices([], []))
        sym = obs = None
        j = first
        while True:
            while j >= len(choices.proposals):
                if choices.batches >= rounds:
                    return None
                if obs is None:
                    sym = self.domain.symbolic_state(self.world, state)
                    obs = self._observe(state, label)
                truth = lambda: Truth(state, sym, self.world.problem)  # noqa: E731
                self.stats.sampler_calls += 1
                batch = sorted(protocol.propose(self.sampler, obs, step.option, self.cfg.k, truth,
                                                skip=len(choices.proposals)), key=lambda p: -p.score)
                choices.batches += 1
                choices.proposals += batch
            if j >= len(choices.results):  # not refined yet
                if self._out_of_budget(start):
                    return None
                self.stats.iterations += 1
                self.stats.proposals_checked += 1
                if self.progress is not None:
                    self.progress(self.stats.iterations, self.cfg.max_iterations, 0.0, self.stats)
                ref = self.refiner.refine(state, step.option, choices.proposals[j])
                good = ref.ok and self.model.facts(self.domain.symbolic_state(self.world, ref.end_state)) == step.after
                if not good:
                    self.stats.infeasible_proposals += 1
                    choices.failures.append((choices.proposals[j], ref))
                choices.results.append(ref if good else None)
            if choices.results[j] is not None:
                return j, choices.results[j]
            j += 1

    @staticmethod
    def _key(skeleton: list[SkeletonStep], i: int, state: WorldState) -> tuple:
        """The cache key of option i's proposals: the option prefix and the continuous state it starts from."""
        return tuple(s.option for s in skeleton[: i + 1]), state_key(state)

    def _out_of_budget(self, start: float) -> bool:
        return (self.stats.iterations >= self.cfg.max_iterations
                or time.perf_counter() - start >= self.cfg.plan_time_limit_s)
