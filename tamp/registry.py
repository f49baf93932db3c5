"""Domains: everything a task brings to the shared planner, as one `Domain` value of plain callables.

The search, solve, datagen and learned code ask the problem's domain (``problem.domain``, chosen
by the problem file's ``domain:`` key) for its world, task model, option refiner, baselines,
expert, execution check and learned-model hooks, and never branch on the domain's name.

    from tamp.registry import get_domain
    domain = get_domain(problem.domain)   # "stack" (the UR5 blocks task) or "navigate"
    world = domain.make_world(problem)

A new domain is a module exposing ``DOMAIN`` plus an entry in `REGISTRY`; a domain kept outside
this repository needs no entry: a problem file names it by its module path (``domain: mypkg.mydomain``),
which every process (datagen workers too) imports the same way. What the shared code relies on
beyond the field comments below (a six-number ee_pose in every observation, stored object poses, ...) is listed in
ARCHITECTURE.md, "What a domain provides".
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable

__all__ = ["Domain", "LearnedHooks", "PromptHooks", "REGISTRY", "DEFAULT_DOMAIN", "FORMATS", "IMPORTERS", "get_domain",
           "domain_of", "get_importer", "known_domains"]

# The domain of a problem file or dataset that names none (files written before there were domains): the one
# place the shared code falls back to a domain by name.
DEFAULT_DOMAIN = "stack"

# name -> module that defines DOMAIN (imported on first use, so loading one domain stays cheap)
REGISTRY: dict[str, str] = {
    "stack": "tamp.domains.stack",
    "navigate": "tamp.domains.navigate",
}

# Problem files of other projects that tamp.problem reads as they are: format name -> module defining IMPORTER,
# with .detect(parsed YAML) -> bool and .load(parsed YAML, source) -> (a problem dict of ours, [note, ...]).
IMPORTERS: dict[str, str] = {
    "drake-tamp": "tamp.domains.stack.drake_tamp",  # rvl-lab-utoronto/drake-tamp's blocks worlds
}
FORMATS = ("auto", "ours", *IMPORTERS)  # what load_problem(format=...) and `tamp.solve --format` take


@dataclass(frozen=True)
class PromptHooks:
    """How a prompted model (labels without objects, objects named by appearance) reads a domain.

    roles: the object-free label vocabulary ("none" first); key_roles: the roles that start an option
    (whose goal the network imagines, and where the prior chooses the option); role(label): a label's role
    ("pick(red):align" -> "pick:align"); option(label, object, target): the option a frame's label and
    objects (names or None) belong to; alternatives(option, present): the options of the same kind over
    the present objects (the prior's candidates, the option itself included); colours(problem): each
    object's appearance {name: (r, g, b)}; prompt(option, colours) -> (prompt_dim,) what the network is
    told of the option's objects; goal_code(goal, colours) -> (goal_dim,) the goal for the value;
    option_goal(goal, option) -> (option_goal_dim,) how the option relates to the goal, for the prior;
    parse_goal(text): a goal as datasets store it (the expert's Trial.goal); prompt_rgb / goal_rgb: the
    (start, stop) index ranges of the RGB colours inside a prompt / a goal code (colour augmentation turns them).
    """

    roles: tuple[str, ...]
    key_roles: tuple[str, ...]
    role: Callable[[str], str]
    option: Callable[[str, Any, Any], Any]
    alternatives: Callable[[Any, list], list]
    colours: Callable[[Any], dict]
    prompt: Callable[[Any, dict], Any]
    goal_code: Callable[[Any, dict], Any]
    option_goal: Callable[[Any, Any], Any]
    parse_goal: Callable[[str], Any]
    prompt_dim: int
    goal_dim: int
    option_goal_dim: int
    prompt_rgb: tuple[tuple[int, int], ...] = ()
    goal_rgb: tuple[tuple[int, int], ...] = ()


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
    pose encoding folds away, e.g. a cube's quarter-turn grasps); default: itself;
    orientation_error_deg(v_pred, v_true): the angle (deg) between two encoded poses' orientations,
    modulo what the domain counts as the same goal (evaluation metrics);
    prompt: `PromptHooks`, for models whose labels do not name objects (any object, any count);
    scene_differences(training problems, problem): how a scene differs from a model's training worlds.
    """

    key_label: Callable[[Any], str]
    key_goal: Callable[[Any, Any], tuple]
    actions: Callable[[tuple], list]
    encode_pose: Callable[[Any], Any]
    decode_pose: Callable[[Any], Any]
    gripper_max: float
    weights: str
    goal_variants: Callable[[Any], list] = lambda X: [X]
    orientation_error_deg: Callable[[Any, Any], float] | None = None
    prompt: PromptHooks | None = None  # a prompted (colour-agnostic) model's hooks; None: fixed-vocabulary models only
    # (previous sub-action label, option) -> whether the option can start after that sub-action (what an
    # observation's previous label tells of the state); the learned prior keeps only those. None: all can
    can_follow: Callable[[str, Any], bool] | None = None
    # (training problem files or shipped names, problem) -> phrases naming how the problem lies outside the
    # worlds those files draw (a failed learned solve prints them); None: the domain cannot tell
    scene_differences: Callable[[list, Any], list] | None = None
    # problem -> the heights (world z of an object's centre, m) its objects can rest at (on a surface, on each
    # other); a camera-anchored model reads a located object's height as the nearest of them. None: as read
    rest_heights: Callable[[Any], Any] | None = None
    # (option, observation) -> the world point (3,) of what the robot holds as the option starts, which cannot be
    # the option's object (a place's target is never the block in the hand), or None; a camera-anchored model
    # leaves the pixels on that point's rays out of the object's heatmap modes. None: nothing is left out
    held_point: Callable[[Any, Any], Any] | None = None
    # What the per-object heads (object yaw / height, learned.views) see of a frame's objects:
    # object_slots: how many of a frame's objects (the first, in the dataset's order) they are shown, padded;
    # visible_objects(poses (N, m, 4, 4), NaN where absent) -> (centres (N, m, 3), 0 where absent; world yaws
    # (N, m); seen (N, m) bool: present and not hidden by another object); None: every present object is seen;
    # column_foot(poses (N, n, 4, 4), ref (N,) object indices, negative: none) -> (N, 3) the centre of what
    # the object stands on at the bottom (e.g. a stack's lowest block); None: the object itself (objects do
    # not stand on each other);
    # height_unit: m, the unit a height head reads z in (about an object's height); None: the model config's
    object_slots: int = 12
    visible_objects: Callable[[Any], tuple] | None = None
    column_foot: Callable[[Any, Any], Any] | None = None
    height_unit: float | None = None


@dataclass(frozen=True)
class Domain:
    """A task domain as plain callables (see each field); the shared code calls only these."""

    name: str
    # (data: dict, source: str, seed: int[, split="train"|"test"]) -> problem; raises ProblemError. split is
    # passed only when a caller asks for one (a training or held-out world); a domain may ignore it
    parse_problem: Callable[..., Any]
    make_world: Callable[..., Any]  # (problem, render=True) -> world with .problem, .initial_state(), .render(state)
    symbolic_state: Callable[[Any, Any], Any]  # (world, WorldState) -> symbolic state
    legal_actions: Callable[[Any], list]  # symbolic -> options (hashable, .labels(), str()) whose preconditions hold
    goal_reached: Callable[[Any, Any], bool]  # (symbolic, problem.goal)
    goal_progress: Callable[[Any, Any], float]  # (symbolic, problem.goal) -> [0, 1], a search heuristic
    vocabulary: Callable[[Any], tuple]  # problem -> label vocabulary ("none" first), the same for every world of its file
    object_names: Callable[[Any], tuple]  # problem -> the objects datasets store (every world of its file), in order
    sampler_observation: Callable[..., Any]  # (world, state, symbolic=None, prev_label="none", image=True) -> Observation
    make_refiner: Callable[..., Any]  # (world, stats, seed, motion_max_checks) -> .refine(state, action, proposal) -> Refinement
    timed: Callable[..., Any]  # (PlanStep, world) -> the step with its trajectory (a 4x4 .goal pose)
    execute: Callable[..., Any]  # (world, state, plan) -> ExecutionResult (success, reason, frames)
    samplers: dict[str, Callable[..., Any]] = field(default_factory=dict)  # baseline name -> (seed) -> GoalSampler
    make_expert: Callable[..., Any] | None = None  # (problem_loader, expert_config(...)) -> .run(seed) -> Trial
    expert_config: Callable[..., Any] | None = None  # (**overrides) -> the expert's settings (a JSON-able dataclass)
    learned: LearnedHooks | None = None  # None: the domain has no learned sampler (baselines only)
    layout: Callable[[Any], dict] | None = None  # problem -> {object name: (x, y)}, to compare worlds by content
    summary_noun: str = "problem"  # how the CLI describes the task ("a stacking problem")
    object_noun: str = "object"  # what the task calls its objects, in its JSON records ("final_block_poses")
    # (problem, plan, start WorldState) -> a physics verdict with .success, .reason, .sim_time_s,
    # .wall_s, .final_poses ({name: 4x4}) and .frames ([(t, WorldState)]); None: the domain has no
    # physics and solve falls back to the kinematic check (`execute`)
    simulate: Callable[..., Any] | None = None
    scene_data: Callable[[Any], dict] | None = None  # problem -> an explicit problem file's data (every pose given)
    parse_option: Callable[[str], Any] | None = None  # str(option) -> the option (to read a saved plan back)
    # problem -> tamp.pddl.model.PddlModel: the task model as a unified-planning problem, for --search pddl
    # (the only caller; it imports unified-planning, the optional extra); None: no PDDL search
    pddl_model: Callable[[Any], Any] | None = None
    # (symbolic, problem.goal) -> {fact: holds}: each goal fact by name ("on(red, blue)"), for a failed search's
    # report of the facts it never reached; None: the report names none
    goal_facts: Callable[[Any, Any], dict] | None = None
    # problem -> why the task suits PDDL skeletons ("3 surfaces, blocks that start stacked") or "" (MCTS suits it):
    # what `--search auto`, the default, reads; None: always MCTS
    skeleton_reason: Callable[[Any], str] | None = None
    # (world, WorldState, the option's timed steps, offset (dx, dy, dyaw)) -> tamp.plan.OptionOutcome: run ONE
    # option with that execution error (physics where the domain has it) and return the state observed after
    # it; None: the domain cannot execute option by option (`python -m tamp.solve --execute` refuses it)
    execute_option: Callable[..., Any] | None = None
    # (world, predicted WorldState, observed WorldState) -> "" or what drifted beyond what the rest of the
    # plan tolerates (an object off where the plan put it); the closed loop re-plans on it
    state_drift: Callable[..., str] | None = None
    execution_noise: tuple[float, float] = (0.0, 0.0)  # the expert's (xy m, yaw rad): the --noise default
    apply_option: Callable[[Any, Any], Any] | None = None  # (symbolic, option) -> the symbolic state after it (heuristics)
    # (world, root WorldState, WorldState, option, [(proposal, its rejected Refinement)]) -> the names of the objects
    # standing in the way of an option no proposal refined there, to be moved first, as a fact of the root (() when
    # none, or when they or the option's object moved since root); the PDDL search learns them as the model's
    # `obstructs` facts. None: the domain finds no obstructions
    obstructions: Callable[..., tuple] | None = None
    # stored robot configurations (a row or rows, (..., n)) -> today's (..., dof): what reads a plan file's trajectory
    # or a dataset's state/q passes them through it, so that those written before the domain changed what its q
    # holds still load (navigation: (x, y, 0, 0, 0, yaw) -> (x, y, yaw)); ValueError for rows it cannot read.
    # None: stored as today
    migrate_q: Callable[[Any], Any] | None = None


def known_domains() -> tuple[str, ...]:
    """The registered domain names."""
    return tuple(REGISTRY)


_loaded: dict[str, Domain] = {}


def get_domain(name: str) -> Domain:
    """The domain called `name`: a registered name, or the module path of a module defining DOMAIN
    (KeyError naming the known ones if it is neither)."""
    if name not in _loaded:
        module = REGISTRY.get(name) or (name if "." in name else None)
        try:
            domain = importlib.import_module(module).DOMAIN if module else None
        except ModuleNotFoundError as err:
            if err.name is None or not module.startswith(err.name):
                raise  # the domain module exists but an import inside it failed
            domain = None
        except AttributeError:
            domain = None
        if not isinstance(domain, Domain):
            raise KeyError(f"unknown domain {name!r} (known: {', '.join(REGISTRY)}, or a module path "
                           "whose module defines DOMAIN)")
        if domain.name != name:
            raise KeyError(f"{module} defines a domain named {domain.name!r}, not {name!r} (a domain outside "
                           "the registry is named by its module path)")
        _loaded[name] = domain
    return _loaded[name]


def domain_of(world_or_problem: Any) -> Domain:
    """The domain of a world (by its problem) or of a problem."""
    problem = getattr(world_or_problem, "problem", world_or_problem)
    name = getattr(problem, "domain", None)
    if not isinstance(name, str):
        raise TypeError(f"{type(problem).__name__} names no domain (a problem carries its domain's name in .domain)")
    return get_domain(name)


def get_importer(name: str) -> Any:
    """The IMPORTER of the foreign problem format `name` (a key of IMPORTERS; KeyError otherwise)."""
    return importlib.import_module(IMPORTERS[name]).IMPORTER
