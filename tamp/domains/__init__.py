"""Domains: everything a task brings to the shared planner, as one `Domain` value of plain callables.

The search, solve, datagen and learned code ask the problem's domain (``problem.domain``, chosen
by the problem file's ``domain:`` key) for its world, task model, option refiner, baselines,
expert, execution check and learned-model hooks, and never branch on the domain's name.

    from tamp.domains import get_domain
    domain = get_domain(problem.domain)   # "stack" (the UR5 blocks task) or "navigate"
    world = domain.make_world(problem)

A new domain is a module exposing ``DOMAIN`` plus an entry in `REGISTRY`.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable

__all__ = ["Domain", "LearnedHooks", "REGISTRY", "get_domain", "domain_of", "known_domains"]

# name -> module that defines DOMAIN (imported on first use, so loading one domain stays cheap)
REGISTRY: dict[str, str] = {
    "stack": "tamp.domains.stack",
    "navigate": "tamp.domains.navigate",
}


@dataclass(frozen=True)
class LearnedHooks:
    """What the learned sampler needs of a domain (numpy only; `learned` adds torch).

    key_label(action): the label whose goal the network imagines for an option;
    key_goal(action, X): the option's key goal (pose 4x4, gripper) from that imagined pose;
    actions(vocab): every option the vocabulary can express (for the prior);
    encode_pose(X) -> (6,) / decode_pose(v) -> 4x4: the robot-pose encoding the network reads and predicts;
    gripper_max: the gripper opening that encodes as 1 (robots without one report 0);
    weights: the shipped weights file, relative to the `learned` package;
    goal_variants(X) -> [X, ...]: the equivalent goals one imagined goal stands for (a symmetry the
    pose encoding folds away, e.g. a cube's quarter-turn grasps); default: itself.
    """

    key_label: Callable[[Any], str]
    key_goal: Callable[[Any, Any], tuple]
    actions: Callable[[tuple], list]
    encode_pose: Callable[[Any], Any]
    decode_pose: Callable[[Any], Any]
    gripper_max: float
    weights: str
    goal_variants: Callable[[Any], list] = lambda X: [X]


@dataclass(frozen=True)
class Domain:
    """A task domain as plain callables (see each field); the shared code calls only these."""

    name: str
    parse_problem: Callable[..., Any]  # (data: dict, source: str, seed: int) -> problem; raises ProblemError
    make_world: Callable[..., Any]  # (problem, render=True) -> world (world.problem, .render, .observe, .plant...)
    symbolic_state: Callable[[Any, Any], Any]  # (world, WorldState) -> symbolic state
    legal_actions: Callable[[Any], list]  # symbolic -> options whose preconditions hold
    goal_reached: Callable[[Any, Any], bool]  # (symbolic, problem.goal)
    goal_progress: Callable[[Any, Any], float]  # (symbolic, problem.goal) -> [0, 1], a search heuristic
    vocabulary: Callable[[Any], tuple]  # problem -> label vocabulary ("none" first)
    object_names: Callable[[Any], tuple]  # problem -> the objects whose poses datasets store, in order
    sampler_observation: Callable[..., Any]  # (world, state, symbolic=None, prev_label="none", image=True)
    make_refiner: Callable[..., Any]  # (world, stats, seed, time_limit) -> object with .refine(state, action, proposal)
    timed: Callable[..., Any]  # (PlanStep, world) -> the step with its trajectory
    execute: Callable[..., Any]  # (world, state, plan) -> ExecutionResult (success, reason, frames)
    samplers: dict[str, Callable[..., Any]] = field(default_factory=dict)  # baseline name -> (seed) -> GoalSampler
    make_expert: Callable[..., Any] | None = None  # (problem_loader, config dict) -> object with .run(seed) -> Trial
    expert_config: Callable[..., Any] | None = None  # (**overrides) -> the expert's settings (a dataclass)
    learned: LearnedHooks | None = None
    summary_noun: str = "problem"  # how the CLI describes the task ("a stacking problem")


def known_domains() -> tuple[str, ...]:
    """The registered domain names."""
    return tuple(REGISTRY)


_loaded: dict[str, Domain] = {}


def get_domain(name: str) -> Domain:
    """The domain called `name` (KeyError naming the known ones if there is none)."""
    if name not in _loaded:
        if name not in REGISTRY:
            raise KeyError(f"unknown domain {name!r} (known: {', '.join(REGISTRY)})")
        _loaded[name] = importlib.import_module(REGISTRY[name]).DOMAIN
    return _loaded[name]


def domain_of(world_or_problem: Any) -> Domain:
    """The domain of a world (by its problem) or of a problem."""
    problem = getattr(world_or_problem, "problem", world_or_problem)
    return get_domain(getattr(problem, "domain", "stack"))
