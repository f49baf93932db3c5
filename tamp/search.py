"""MCTS over options with PUCT (after Paxton et al.): the sampler's prior on option edges, its
value at new leaves, children from its k goal proposals with progressive widening, and lazy,
cached geometric verification (IK, motion, grasp/release rules) of each proposal on first use.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .registry import domain_of
from .motion.core import DEFAULT_MAX_CHECKS
from .plan import Plan, Refinement, SearchOutcome, SearchStats
from . import protocol
from .protocol import GoalProposal, GoalSampler, Truth
from .state import Observation, WorldState

Action = object  # an option of the world's domain (hashable; .labels() gives its sub-action labels)
SymbolicState = object  # the domain's symbolic state


def prior_with_unscored_at_mean(prior: dict, acts: list) -> dict:
    """The prior of each legal option, clipped at 0; an option the sampler's prior leaves out (one it has no
    opinion of: a learned model's untrained option) gets the mean of those it scores, not 0, so the search
    still tries it. A prior that scores every option (or none) is as given."""
    scored = [max(prior[a], 0.0) for a in acts if a in prior]
    fill = sum(scored) / len(scored) if scored else 0.0
    return {a: max(prior[a], 0.0) if a in prior else fill for a in acts}


@dataclass
class SearchConfig:
    """Budget and exploration constants of the search."""

    # The counted budget that decides results (same seed, same plan, any load). It is sized to end well
    # before the cap: 250 iterations of the learned sampler's hardest held-out stack_random worlds took
    # about 120 s on a 2-core machine with two data-generation processes beside it (2 it/s), 30-40 s idle.
    max_iterations: int = 250
    plan_time_limit_s: float = 300.0  # wall-clock safety cap: it only stops a search, which then says so
    k: int = 8  # proposals asked of the sampler per option, per round
    proposal_rounds: int = 4  # an option whose proposals all failed asks for k more, this many times
    c_puct: float = 1.5
    widen_k0: float = 1.0  # verified children allowed at an option edge: floor(k0 * (N + 1) ** alpha)
    widen_alpha: float = 0.25  # (at least one; a new proposal is also tried whenever all tried ones failed)
    max_depth: int = 12
    stop_at_first: bool = True  # return the first verified plan (anytime search otherwise)
    motion_max_checks: int = DEFAULT_MAX_CHECKS  # validity checks one motion query may spend (counted)
    progress_weight: float = 0.5  # leaf value = (1 - w) * sampler value + w * the task model's goal progress
    fpu_reduction: float = 0.3  # first-play urgency: an untried option counts as its node's value minus this
    batch_proposals: bool = True  # a sampler with propose_many: a node's options' first proposals in one call


@dataclass(eq=False)
class _Child:
    proposal: GoalProposal
    refinement: Refinement
    node: "_Node | None"


@dataclass(eq=False)
class _Edge:
    action: Action
    prior: float
    visits: int = 0
    value_sum: float = 0.0
    proposals: list[GoalProposal] | None = None
    children: list[_Child] = field(default_factory=list)
    rounds: int = 0
    max_rounds: int = 1

    @property
    def exhausted(self) -> bool:
        return (self.proposals is not None and self.rounds >= self.max_rounds
                and len(self.children) == len(self.proposals)
                and not any(c.node is not None and not c.node.dead for c in self.children))


@dataclass(eq=False)
class _Node:
    state: WorldState
    symbolic: SymbolicState
    depth: int
    terminal: bool
    value: float
    edges: list[_Edge] | None = None
    visits: int = 0
    dead: bool = False
    prev_label: str = "none"
    obs: Observation | None = None  # the sampler's view, made once: its prior, value and proposals reuse it
    batch: dict | None = None  # first-round proposals fetched for all options at once, awaiting their edge


class MCTS:
    """Searches options; `run()` returns its SearchOutcome (`search()` the best verified Plan found, or None)."""

    def __init__(self, world, sampler: GoalSampler, refiner, config: SearchConfig,
                 stats: SearchStats, rng: np.random.Generator) -> None:
        self.world, self.sampler, self.refiner, self.cfg, self.stats = world, sampler, refiner, config, stats
        self.stop_reason = "budget"
        self.deepest: list[str] = []  # the longest run of refined options any descent made
        self.facts_held: set[str] = set()  # the goal facts that held in a state the search reached
        self.goal_facts: set[str] = set()
        self.domain = domain_of(world)  # the task model: symbolic state, legal options, goal tests
        self.rng = rng
        self.best: list | None = None
        self.root: _Node | None = None
        self.best_value = 0.0  # the highest leaf value a descent has reached (progress reports it)
        self.progress = None  # optional callable(iteration, budget, best_value, stats), e.g. tamp.progress

    # -- sampler access (counted) -------------------------------------------------------------
    def observe(self, state: WorldState, prev_label: str = "none") -> Observation:
        """The sampler's view of a node; samplers with `needs_image = False` skip the render."""
        return self.domain.sampler_observation(self.world, state, prev_label,
                                               image=getattr(self.sampler, "needs_image", True))

    def node_obs(self, node: "_Node") -> Observation:
        """The node's observation, rendered once and handed to every sampler call at the node (so a
        sampler can encode it once for the prior, the value and all options' proposals)."""
        if node.obs is None:
            node.obs = self.observe(node.state, node.prev_label)
        return node.obs

    def truth(self, node: "_Node"):
        """The node's true scene, built only when a sampler that declares `needs_truth` asks for it."""
        return lambda: Truth(node.state, node.symbolic, self.world.problem)

    def propose(self, node: "_Node", action: Action, drawn: int = 0) -> list[GoalProposal]:
        """The sampler's k proposals of `action` at `node` (baselines that need it also get the truth; a
        ranked sampler the number `drawn` before, to give the next k). A sampler with `propose_many` is
        asked, the first time, for every option of the node at once."""
        if node.batch and action in node.batch:
            return node.batch.pop(action)
        self.stats.sampler_calls += 1
        many = self.cfg.batch_proposals and callable(getattr(self.sampler, "propose_many", None))
        if many and node.batch is None and node.edges:
            pending = [e.action for e in node.edges if e.proposals is None]
            node.batch = protocol.propose_all(self.sampler, self.node_obs(node), pending, self.cfg.k, self.truth(node))
            return node.batch.pop(action)
        return protocol.propose(self.sampler, self.node_obs(node), action, self.cfg.k, self.truth(node), skip=drawn)

    def expand(self, node: _Node) -> None:
        """Give `node` an edge per legal option, each with its share of the sampler's prior (seeded tie order)."""
        acts = self.domain.legal_actions(node.symbolic)
        self.stats.sampler_calls += 1
        prior = protocol.prior(self.sampler, self.node_obs(node), self.truth(node)) if acts else {}
        p = prior_with_unscored_at_mean(prior, acts)
        total = sum(p.values())
        node.edges = [_Edge(a, (p[a] / total) if total > 0 else 1.0 / len(acts)) for a in acts]
        # Ties broken by a seeded shuffle so equal priors do not always favour the first option.
        order = self.rng.permutation(len(node.edges))
        node.edges = [node.edges[i] for i in order]

    def make_node(self, state: WorldState, depth: int, prev_label: str = "none") -> _Node:
        """The node of `state`: terminal (goal reached, or a dead end) or valued by the sampler and the goal progress."""
        d, goal = self.domain, self.world.problem.goal
        sym = d.symbolic_state(self.world, state)
        self._note_facts(sym)
        if d.goal_reached(sym, goal):
            return _Node(state, sym, depth, terminal=True, value=1.0, prev_label=prev_label)
        if depth >= self.cfg.max_depth or not d.legal_actions(sym):
            return _Node(state, sym, depth, terminal=True, value=0.0, dead=True, prev_label=prev_label)
        node = _Node(state, sym, depth, terminal=False, value=0.0, prev_label=prev_label)
        self.stats.sampler_calls += 1
        w = self.cfg.progress_weight
        sampled = protocol.value(self.sampler, self.node_obs(node), self.truth(node))
        node.value = (1 - w) * sampled + w * d.goal_progress(sym, goal)
        return node

    # -- the search ------------------------------------------------------------------------------
    def run(self, root_state: WorldState, prev_label: str = "none") -> SearchOutcome:
        """The search from `root_state` and what it found (`SearchOutcome`): what callers read."""
        plan = self.search(root_state, prev_label)
        return SearchOutcome.of(plan, [(e.action, c.refinement) for e, c in self.best or ()], self.stop_reason,
                                deepest=tuple(self.deepest), never_reached=self.never_reached())

    def never_reached(self) -> tuple[str, ...]:
        """The goal facts that held in no state this search reached (sorted; () where the domain names none)."""
        return tuple(sorted(self.goal_facts - self.facts_held))

    def _note_facts(self, sym) -> None:
        facts_of = self.domain.goal_facts
        if facts_of is not None:
            facts = facts_of(sym, self.world.problem.goal)
            self.goal_facts |= set(facts)
            self.facts_held |= {f for f, held in facts.items() if held}

    def search(self, root_state: WorldState, prev_label: str = "none") -> Plan | None:
        """The plan from `root_state`; `prev_label`: the sub-action that led there (a re-plan mid-task)."""
        start = time.perf_counter()
        root = self.root = self.make_node(root_state, 0, prev_label)
        self.stop_reason = "budget"
        if root.terminal:
            self.stop_reason = "found" if root.value > 0 else "exhausted"
            return Plan((), ()) if root.value > 0 else None
        it = 0
        while it < self.cfg.max_iterations:
            if time.perf_counter() - start >= self.cfg.plan_time_limit_s:
                self.stop_reason = "wall_clock"
                break
            it += 1
            if root.dead:
                self.stop_reason = "exhausted"
                break
            path: list[tuple[_Edge, _Child]] = []
            leaf_value = self._simulate(root, path)
            self.best_value = max(self.best_value, leaf_value)
            if self.progress is not None:
                self.progress(it, self.cfg.max_iterations, self.best_value, self.stats)
            for edge, _ in path:
                edge.visits += 1
                edge.value_sum += leaf_value
            root.visits += 1
            if self.best is not None and self.cfg.stop_at_first:
                break
        self.stats.iterations += it
        if self.best is None:
            return None
        options = tuple(e.action for e, _ in self.best)
        steps = tuple(self.domain.timed(s, self.world) for _, c in self.best for s in c.refinement.steps)
        return Plan(options, steps)

    def _simulate(self, node: _Node, path: list) -> float:
        """One descent: select, widen or follow, refine lazily, evaluate; returns the leaf value."""
        while True:
            if node.edges is None:
                self.expand(node)
            live = [e for e in node.edges if not e.exhausted]
            if not live:
                node.dead = True
                return 0.0
            edge = max(live, key=lambda e: self._puct(node, e))
            child = self._widen_or_follow(node, edge)
            if child is None:  # the new proposal failed verification
                path.append((edge, None))
                return 0.0
            path.append((edge, child))
            if len(path) > len(self.deepest):
                self.deepest = [str(e.action) for e, _ in path]
            nxt = child.node
            if nxt.terminal:
                if nxt.value > 0 and (self.best is None or len(path) < len(self.best)):
                    self.best = list(path)
                return nxt.value
            if nxt.visits == 0:
                nxt.visits = 1
                return nxt.value
            nxt.visits += 1
            node = nxt

    def _puct(self, node: _Node, e: _Edge) -> float:
        q = e.value_sum / e.visits if e.visits else node.value - self.cfg.fpu_reduction
        return q + self.cfg.c_puct * e.prior * math.sqrt(node.visits + 1) / (1 + e.visits)

    def _widen_or_follow(self, node: _Node, edge: _Edge) -> _Child | None:
        good = [c for c in edge.children if c.node is not None and not c.node.dead]
        tried_all = edge.proposals is not None and len(edge.children) == len(edge.proposals)
        if edge.proposals is None or (tried_all and not good and edge.rounds < self.cfg.proposal_rounds):
            props = self.propose(node, edge.action, len(edge.proposals or []))
            edge.proposals = (edge.proposals or []) + sorted(props, key=lambda p: -p.score)
            edge.rounds += 1
            edge.max_rounds = self.cfg.proposal_rounds
        allowed = max(1, math.floor(self.cfg.widen_k0 * (edge.visits + 1) ** self.cfg.widen_alpha))
        good = [c for c in edge.children if c.node is not None and not c.node.dead]
        if (len(edge.children) < len(edge.proposals)) and (len(edge.children) < allowed or not good):
            prop = edge.proposals[len(edge.children)]
            self.stats.proposals_checked += 1
            ref = self.refiner.refine(node.state, edge.action, prop)
            child = _Child(prop, ref, None)
            edge.children.append(child)
            if not ref.ok:
                self.stats.infeasible_proposals += 1
                return None
            child.node = self.make_node(ref.end_state, node.depth + 1, edge.action.labels()[-1])
            return child
        if not good:
            return None
        # follow the most promising verified child; visits spread the search over siblings
        return max(good, key=lambda c: c.node.value + 1e-3 * c.proposal.score - 0.1 * c.node.visits)


class GreedySearch:
    """The papers' greedy search over imagined futures: at each state take the (option, goal)
    with the highest prior x imagined value that survives geometric verification; no backtracking
    beyond trying the next-best goal or option at the same state."""

    def __init__(self, world, sampler: GoalSampler, refiner, config: SearchConfig,
                 stats: SearchStats, rng: np.random.Generator) -> None:
        # the MCTS whose public node methods (make_node, expand, node_obs, truth) build greedy's nodes
        self.tree = MCTS(world, sampler, refiner, config, stats, rng)
        self.world, self.sampler, self.refiner, self.cfg, self.stats = world, sampler, refiner, config, stats
        self.root: _Node | None = None
        self.best: list | None = None
        self.progress = None  # optional callable(iteration, budget, best_value, stats), e.g. tamp.progress

    def run(self, root_state: WorldState, prev_label: str = "none") -> SearchOutcome:
        """The search from `root_state` and what it found (`SearchOutcome`): what callers read."""
        plan = self.search(root_state, prev_label)
        return SearchOutcome.of(plan, [(e.action, c.refinement) for e, c in self.best or ()], self.stop_reason,
                                deepest=tuple(self.tree.deepest), never_reached=self.tree.never_reached())

    def search(self, root_state: WorldState, prev_label: str = "none") -> Plan | None:
        start = time.perf_counter()
        h = self.tree
        node = self.root = h.make_node(root_state, 0, prev_label)
        path: list[tuple[_Edge, _Child]] = []
        self.stop_reason = "exhausted"
        while not node.terminal:
            if time.perf_counter() - start > self.cfg.plan_time_limit_s:
                self.stop_reason = "wall_clock"
                return None
            h.expand(node)
            self.stats.sampler_calls += 1
            proposals = protocol.propose_all(self.sampler, h.node_obs(node), [e.action for e in node.edges], self.cfg.k,
                                             h.truth(node))  # one call for every option (one render, one encoding)
            ranked = []
            for edge in node.edges:
                edge.proposals = sorted(proposals[edge.action], key=lambda p: -p.score)
                ranked += [(edge.prior * max(p.score, 1e-6), i, edge, p) for i, p in enumerate(edge.proposals)]
            ranked.sort(key=lambda r: (-r[0], r[1]))
            chosen = None
            for _, _, edge, prop in ranked:
                self.stats.iterations += 1
                if self.progress is not None:
                    self.progress(self.stats.iterations, self.cfg.max_iterations, node.value, self.stats)
                self.stats.proposals_checked += 1
                ref = self.refiner.refine(node.state, edge.action, prop)
                child = _Child(prop, ref, None)
                edge.children.append(child)
                if ref.ok:
                    child.node = h.make_node(ref.end_state, node.depth + 1, edge.action.labels()[-1])
                    if not child.node.dead or child.node.value > 0:
                        chosen = (edge, child)
                        break
                else:
                    self.stats.infeasible_proposals += 1
            if chosen is None:
                return None
            path.append(chosen)
            h.deepest = [str(e.action) for e, _ in path]
            node = chosen[1].node
        if node.value <= 0:
            return None
        self.best = path
        return Plan(tuple(e.action for e, _ in path),
                    tuple(h.domain.timed(s, self.world) for _, c in path for s in c.refinement.steps))


def _pddl_search(*args, **kwargs):
    """PDDL skeletons refined with the sampler (`tamp.pddl.focused.FocusedSearch`); unified-planning
    is imported only here, when this search is asked for."""
    from .pddl import require_planners

    require_planners()
    from .pddl.focused import FocusedSearch

    return FocusedSearch(*args, **kwargs)


SEARCHES = {"mcts": MCTS, "greedy": GreedySearch, "pddl": _pddl_search}


def check_search(name: str) -> None:
    """A one-line error for an unknown search (ParameterError "search: ..."), or for pddl without its extra."""
    from .errors import ParameterError

    if name == "auto":  # chosen by the problem (tamp.solver.choose_search)
        return
    if name not in SEARCHES:
        raise ParameterError("search", f"unknown search {name!r} (choose from auto, {', '.join(SEARCHES)})")
    if name == "pddl":
        from .pddl import require_planners

        require_planners()


def imagined_rows(search, max_alternatives: int = 3) -> list[dict]:
    """For each node along the chosen plan (or the root alone): the state, the proposals the search
    looked at, each with its action, score and status (chosen, infeasible, feasible, untried), and
    "actual": the world state where the chosen option's first sub-action really ended (the moment
    its imagined goal image pictures), None where nothing was chosen."""
    chosen = [c for _, c in (search.best or [])]
    rows, node = [], search.root
    for depth in range(len(chosen) + 1):
        if node is None or node.edges is None:
            break
        pick = chosen[depth] if depth < len(chosen) else None
        entries = []
        edges = sorted(node.edges, key=lambda e: (not any(c is pick for c in e.children), -e.prior))
        for edge in edges[: 1 + max_alternatives]:
            for i, p in enumerate(edge.proposals or []):
                c = edge.children[i] if i < len(edge.children) else None
                status = "untried" if c is None else ("chosen" if c is pick else
                                                      ("feasible" if c.refinement.ok else "infeasible"))
                entries.append({"action": str(edge.action), "score": p.score, "status": status, "image": p.image,
                                "reason": c.refinement.reason if c is not None else ""})
        actual = None
        if pick is not None and pick.refinement.steps:
            first = pick.refinement.steps[0]
            if first.start_state is not None and len(first.waypoints):
                actual = first.start_state.with_q(first.waypoints[-1])
        rows.append({"state": node.state, "entries": entries, "actual": actual})
        node = pick.node if pick is not None else None
    return rows
