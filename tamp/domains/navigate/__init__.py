"""The navigation domain: a Husky-sized base drives to a standoff pose facing one of four objects
(barrel, barricade, pylon, block) in a cluttered yard, seen by an overhead 64x64 camera.

It plugs into the shared search, solve, datagen and learned code through `DOMAIN` (tamp.domains):
option investigate(object) with the label "investigate(object):drive", OMPL Reeds-Shepp motions
with Drake collision checks, geometric and uniform baselines, a noisy expert, an execution check,
execution in Drake's simulator (`sim`) and explicit scene files (`problem.scene_data`).
"""
from __future__ import annotations

import math

import numpy as np

from ...state import Observation, WorldState
from ...registry import Domain, LearnedHooks
from . import task
from .samplers import sampler_observation


def encode_pose(X: np.ndarray) -> np.ndarray:
    """(6,) float32 of a base pose: x, y, z (m), cos yaw, sin yaw, and 0 (roll and pitch are fixed).

    Heading as (cos, sin) has no wrap-around at +-pi, where a standoff pose may face."""
    X = np.asarray(X, float)
    yaw = math.atan2(X[1, 0], X[0, 0])
    return np.array([X[0, 3], X[1, 3], X[2, 3], math.cos(yaw), math.sin(yaw), 0.0], np.float32)


def decode_pose(v: np.ndarray) -> np.ndarray:
    """The 4x4 base pose of an encoded vector (z kept, heading from the (cos, sin) pair)."""
    v = np.asarray(v, float)
    X = task.pose_of_q([v[0], v[1], math.atan2(v[4], v[3])])
    X[2, 3] = v[2]
    return X


def heading_error_deg(pred: np.ndarray, true: np.ndarray) -> float:
    """Angle (deg, in [0, 180]) between the headings of two encoded base poses."""
    a = math.atan2(pred[4], pred[3]) - math.atan2(true[4], true[3])
    return abs(math.degrees(math.atan2(math.sin(a), math.cos(a))))


def _parse(data, source, seed, split="train"):
    """A navigation world; the yard holds nothing out of training, so both splits give the same world."""
    from .problem import parse_navigate
    return parse_navigate(data, source, seed)


def _world(problem, render: bool = True):
    from .world import NavWorld
    return NavWorld(problem, render=render)


def _refiner(world, stats, seed: int = 0, max_checks: int | None = None):
    from .skills import DriveRefiner
    return DriveRefiner(world, stats, seed, max_checks)


def _timed(step, world=None):
    from .skills import timed
    return timed(step, world)


def _execute(world, state, plan):
    from .execute import execute
    return execute(world, state, plan)


def _simulate(problem, plan, start_state=None):
    from .sim import simulate
    return simulate(problem, plan, start_state)


def _scene_data(problem):
    from .problem import scene_data
    return scene_data(problem)


def _parse_option(text: str) -> task.Investigate:
    """'investigate(barrel)' (str of an Investigate) -> the option."""
    import re
    m = re.fullmatch(r"investigate\(([^():=,]+)\)", text.strip())
    if m is None:
        raise ValueError(f"not a navigation option: {text!r}")
    return task.Investigate(m[1])
def _execute_option(world, state, steps, offset):
    from .run_option import execute_option
    return execute_option(world, state, steps, offset)


def _geometric(seed: int = 0):
    from .samplers import GeometricNavSampler
    return GeometricNavSampler(seed=seed)


def _heuristic(seed: int = 0):
    """Geometric proposals with the task model's goal-progress prior and value (tamp.heuristic)."""
    from ...composite import CompositeSampler
    from ...heuristic import HeuristicScorer
    return CompositeSampler(_geometric(seed), HeuristicScorer())


def _uniform(seed: int = 0):
    from .samplers import UniformNavSampler
    return UniformNavSampler(seed=seed)


def _pddl_model(problem):
    from .pddl import pddl_model  # unified-planning: only for --search pddl
    return pddl_model(problem)


def _expert(loader, config):
    from .expert import NavExpert
    return NavExpert(loader, config)


def _expert_config(**kw):
    from .expert import NavExpertConfig
    return NavExpertConfig(**kw)


DOMAIN = Domain(
    name="navigate",
    parse_problem=_parse,
    make_world=_world,
    symbolic_state=task.symbolic_state,
    legal_actions=task.legal_actions,
    goal_reached=task.goal_reached,
    goal_progress=task.goal_progress,
    vocabulary=task.label_vocabulary,
    object_names=lambda problem: tuple(problem.object_names),
    sampler_observation=sampler_observation,
    make_refiner=_refiner,
    timed=_timed,
    execute=_execute,
    samplers={"geometric": _geometric, "uniform": _uniform, "heuristic": _heuristic},
    make_expert=_expert,
    expert_config=_expert_config,
    learned=LearnedHooks(key_label=lambda a: a.labels()[0], key_goal=lambda a, X: (np.array(X), 0.0),
                         actions=lambda vocab: task.all_actions(task.objects_of(vocab)),
                         encode_pose=encode_pose, decode_pose=decode_pose, gripper_max=1.0,
                         weights="weights/navigate/model.pt", orientation_error_deg=heading_error_deg),
    summary_noun="a navigation problem",
    layout=lambda problem: {o.name: o.position[:2] for o in (*problem.objects, *problem.clutter)},
    simulate=_simulate,
    scene_data=_scene_data,
    parse_option=_parse_option,
    pddl_model=_pddl_model,
    execute_option=_execute_option,  # kinematic, with the expert's end-pose error (the simulator replays whole plans only)
    execution_noise=(0.15, 0.15),  # the expert's (expert.NavExpertConfig)
    apply_option=lambda s, a: task.NavSymbolic(s.objects, a.target),
    migrate_q=task.migrate_q,  # plan files and datasets that stored q as (x, y, 0, 0, 0, yaw)
)
