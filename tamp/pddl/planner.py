"""Skeletons from a PDDL planner (unified-planning's Fast Downward, else pyperplan): the domain's
model from a start state, each failed binding as an effect that makes its state a dead end, and
the sampler's prior as action costs (so the planner returns the likeliest skeleton first)."""
from __future__ import annotations

import functools
import itertools
import time
from dataclasses import dataclass
from pathlib import Path

import unified_planning.shortcuts as up
from unified_planning.engines import CompilationKind, PlanGenerationResultStatus

from .model import PddlModel

up.get_environment().credits_stream = None  # the planners' credits banner on every call

# Optimal for the action costs (the prior's order), and it supports the conditional effects the
# failed bindings add; the paper's task models ground to a few hundred states and plan in milliseconds.
FD_SEARCH = "astar(hmax())"
# A blocks world of a dozen objects grounds to millions of states, where the optimal search runs for many
# minutes (on drake-tamp's distractors, clutter, sorting and random problems it found no plan in 20 s). There
# the planner uses weighted A* on the FF heuristic (w = 2, lazy, with preferred operators): it reads the action
# costs, and its skeletons were as short as the optimal ones on most problems tried (12 steps where greedy FF
# search gave 20-32), found in 0.2-2 s. No spaces: the option reaches Fast Downward's command line.
FD_BIG = "lazy_wastar([ff()],w=2,preferred=[ff()])"
# When FD_BIG finds no skeleton within BIG_SLICE_S (many failed bindings make its search hard), greedy FF search
# (which ignores the costs, and handles the same conditional effects) takes over, and keeps to it for the rest.
FD_GREEDY = "lazy_greedy([ff()],preferred=[ff()])"
BIG_SLICE_S = 5.0
# Groundings up to this many state atoms (every shipped stacking and navigation problem: at most 65) get the
# optimal search alone; bigger ones get FD_BIG, then FD_GREEDY. Each choice is the same on any machine, except
# the switch to FD_GREEDY, which depends on the machine's speed.
SMALL_GROUNDING = 100
FAILED = "binding_failed"  # the dead-end fluent the failed bindings set
SOLVED = (PlanGenerationResultStatus.SOLVED_SATISFICING, PlanGenerationResultStatus.SOLVED_OPTIMALLY)
# The engine ended without an answer (it crashed, ran out of memory, or refused the problem): not a proof that
# no skeleton exists. One such call is retried once; a second one ends the search, naming the engine's status.
ENGINE_FAILED = (PlanGenerationResultStatus.INTERNAL_ERROR, PlanGenerationResultStatus.MEMOUT,
                 PlanGenerationResultStatus.UNSUPPORTED_PROBLEM)
PYPERPLAN_COMPILATIONS = (CompilationKind.QUANTIFIERS_REMOVING, CompilationKind.GROUNDING,
                          CompilationKind.CONDITIONAL_EFFECTS_REMOVING,
                          CompilationKind.DISJUNCTIVE_CONDITIONS_REMOVING,
                          CompilationKind.NEGATIVE_CONDITIONS_REMOVING)


@dataclass(frozen=True)
class Binding:
    """An option that could not be refined in a symbolic state: that state's true facts and the
    plan action (schema name, object names). Re-planning treats the pair as a dead end."""

    state: frozenset
    action: str
    args: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class SkeletonStep:
    """One action of a skeleton: the schema and objects, the domain's option, the facts before and after."""

    action: str
    args: tuple[str, ...]
    option: object
    before: frozenset
    after: frozenset


def default_engine() -> str:
    """'fast-downward' when up-fast-downward is installed, else 'pyperplan'."""
    try:
        import up_fast_downward  # noqa: F401
    except ImportError:
        return "pyperplan"
    return "fast-downward"


class SkeletonPlanner:
    """Plans skeletons of a `PddlModel` from a start state; `plan(blocked)` avoids the failed bindings."""

    def __init__(self, model: PddlModel, start_facts: frozenset, costs: dict | None = None,
                 engine: str | None = None) -> None:
        self.model, self.engine = model, engine or default_engine()
        self.base = model.problem.clone()
        self.atoms = [f(*args) for f in model.state_fluents
                      for args in itertools.product(*(self.base.objects(p.type) for p in f.signature))]
        for atom in self.atoms:
            self.base.set_initial_value(atom, atom in start_facts)
        self.start = frozenset(start_facts)
        self.costs = costs or {}
        self.timed_out = False  # the last plan() call ran out of its time, rather than finding no plan
        self.greedy = False  # FD_BIG timed out once (a big grounding): the rest of the search is FD_GREEDY
        self.inapplicable = 0  # plans the engine returned that do not apply in the model (seen under parallel runs)
        self.engine_error = ""  # the last plan() call's engine failed twice (`ENGINE_FAILED`): its status and log

    def assume(self, facts) -> None:
        """Make these facts (ground fluents outside the model's state fluents, e.g. learned obstructions)
        true in the start state of every later skeleton."""
        for fact in facts:
            self.base.set_initial_value(fact, True)

    def retract(self, facts) -> None:
        """Make facts assumed earlier (`assume`) false again in the start state of every later skeleton."""
        for fact in facts:
            self.base.set_initial_value(fact, False)

    def task(self, blocked: list[Binding]):
        """The unified-planning problem whose plans avoid every binding in `blocked`, with the skeleton costs (what
        each engine call plans; benchmarks/skeleton_search.py times the engines on it)."""
        p = self.base.clone()
        failed = up.Fluent(FAILED, up.BoolType())
        p.add_fluent(failed, default_initial_value=False)
        for a in p.actions:
            a.add_precondition(up.Not(failed))
        p.add_goal(up.Not(failed))
        for b in blocked:
            a = p.action(b.action)
            same = [up.Equals(par, p.object(o)) for par, o in zip(a.parameters, b.args)]
            state = [atom if atom in b.state else up.Not(atom) for atom in self.atoms]
            a.add_effect(failed, True, up.And(*same, *state))
        if self.costs and self.engine != "pyperplan":  # pyperplan plans by length only
            self._add_costs(p)
        return p

    def _add_costs(self, p) -> None:
        metric = {}
        for a in p.actions:
            f = up.Fluent(f"cost_{a.name}", up.IntType(), **{par.name: par.type for par in a.parameters})
            p.add_fluent(f, default_initial_value=1)
            for objs in itertools.product(*(p.objects(par.type) for par in a.parameters)):
                cost = self.costs.get(self.model.option_of(a.name, tuple(o.name for o in objs)))
                if cost is not None:
                    p.set_initial_value(f(*objs), int(cost))
            metric[a] = f(*a.parameters)
        p.add_quality_metric(up.MinimizeActionCosts(metric))

    def plan(self, blocked: list[Binding], timeout_s: float | None = None) -> list[SkeletonStep] | None:
        """The planner's skeleton avoiding every blocked binding (None: there is none, or, with `timed_out`
        set, none was found within `timeout_s` seconds, or the engine's plan did not apply: `inapplicable`, or,
        with `engine_error` set, the engine failed twice)."""
        self.timed_out, self.engine_error = False, ""
        start = time.perf_counter()
        result, plan = self._solve(blocked, timeout_s)
        if result.status in ENGINE_FAILED:  # a crash is not an answer: ask once more with the time left
            rest = None if timeout_s is None else max(0.1, timeout_s - (time.perf_counter() - start))
            result, plan = self._solve(blocked, rest)
            if result.status in ENGINE_FAILED:
                self.engine_error = f"{self.engine} ended with {result.status.name} twice{_log_tail(result)}"
        if result.status == PlanGenerationResultStatus.TIMEOUT:
            self.timed_out = True
        if result.status not in SOLVED or plan is None:
            return None
        steps = self._steps([(ai.action.name, tuple(x.object().name for x in ai.actual_parameters))
                             for ai in plan.actions])
        self.inapplicable += steps is None
        return steps

    def _solve(self, blocked: list[Binding], timeout_s: float | None):
        """One engine call on the problem avoiding `blocked`: (its result, its plan in the model's actions)."""
        p = self.task(blocked)
        if self.engine == "pyperplan":
            compiled, map_backs = p, []
            for kind in PYPERPLAN_COMPILATIONS:  # one at a time: unified-planning 1.3's pipeline mis-derives kinds
                with up.Compiler(problem_kind=compiled.kind, compilation_kind=kind) as c:
                    res = c.compile(compiled, kind)
                compiled = res.problem
                map_backs.append(res.map_back_action_instance)
            with up.OneshotPlanner(name="pyperplan") as planner:
                result = planner.solve(compiled, timeout=timeout_s)
            plan = result.plan
            for back in reversed(map_backs):
                plan = None if plan is None else plan.replace_action_instances(back)
        else:
            result = self._fast_downward(p, timeout_s)
            plan = result.plan
        return result, plan

    def _fast_downward(self, p, timeout_s: float | None):
        """The optimal search for a small grounding; for a big one FD_BIG for BIG_SLICE_S, then, once it timed
        out, FD_GREEDY for the rest of this call and every later one."""
        if len(self.atoms) <= SMALL_GROUNDING:
            return solve_fast_downward(p, FD_SEARCH, timeout_s)
        start, rest = time.perf_counter(), timeout_s
        if not self.greedy:
            result = solve_fast_downward(p, FD_BIG, BIG_SLICE_S if timeout_s is None else min(BIG_SLICE_S, timeout_s))
            if result.status != PlanGenerationResultStatus.TIMEOUT:
                return result
            self.greedy = True
            rest = None if timeout_s is None else timeout_s - (time.perf_counter() - start)
            if rest is not None and rest <= 0:
                return result
        return solve_fast_downward(p, FD_GREEDY, rest)

    def _steps(self, actions: list[tuple[str, tuple[str, ...]]]) -> list[SkeletonStep] | None:
        """The skeleton's steps with the facts each starts and ends in (unified-planning's simulator); None
        when a step does not apply where the one before it left the model."""
        steps = []
        with up.SequentialSimulator(self.base) as sim:
            state = sim.get_initial_state()
            before = self.start
            for name, args in actions:
                action = self.base.action(name)
                state = sim.apply(state, action, [self.base.object(o) for o in args])
                if state is None:
                    return None
                after = frozenset(a for a in self.atoms if state.get_value(a).bool_constant_value())
                steps.append(SkeletonStep(name, args, self.model.option_of(name, args), before, after))
                before = after
        return steps


def _log_tail(result) -> str:
    """The last non-empty line the engine wrote (': ...'), or '' when it wrote none."""
    lines = [line for message in (result.log_messages or []) for line in message.message.splitlines() if line.strip()]
    return f": {lines[-1].strip()}" if lines else ""


def solve_fast_downward(p, search: str, timeout_s: float | None):
    """One Fast Downward call with this search configuration (its result; status TIMEOUT past `timeout_s`)."""
    with _private_sas_engine()(fast_downward_search_config=search) as planner:
        return planner.solve(p, timeout=timeout_s)


@functools.cache
def _private_sas_engine():
    """unified-planning's Fast Downward engine with the translator's output beside the plan file, in the call's own
    temporary folder. By default the driver writes ./output.sas, where two planners run from one folder (two
    benchmark shards, two workers) overwrite and delete each other's task: seen as crashes, "no plan" for a
    solvable task, and plans that do not apply. Made once, on the first call (up-fast-downward is optional)."""
    from up_fast_downward import FastDownwardPDDLPlanner

    class PrivateSasFastDownward(FastDownwardPDDLPlanner):
        def _base_cmd(self, plan_filename: str):
            return super()._base_cmd(plan_filename) + ["--sas-file", str(Path(plan_filename).with_name("output.sas"))]

    return PrivateSasFastDownward
