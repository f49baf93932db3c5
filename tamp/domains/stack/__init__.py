"""The stacking domain: a UR5 stacks coloured blocks on a table around obstacles.

Its modules: `types` and `problem` (the problem and its YAML schema; `problem_parse`, `problem_sample`,
`problem_surfaces`, `problem_goal`, `problem_check`, `problem_write` its parts), `world` (the Drake model; `scene_models`
the table or surfaces, obstacles and blocks it shares with the simulator),
`options` (pick/place options, labels, symbolic state, goal), `contact` (quasi-static grasp and
release rules), `refine` (an option and key goal -> verified motions), `execute` (the execution
check), `sim` (execution in Drake's simulator; `sim_build` its plant, `sim_checks` its verdict), `run_option` (one option in the simulator with execution error), `obstruction` (which objects stand in the way of a pick), `samplers` (geometric and uniform baselines), `expert` (demonstrations), `encoding` (the
learned model's tool-pose encoding), `views` (what its per-block heads see of stacked blocks). This module registers them as the `DOMAIN` record.
"""
from __future__ import annotations

import numpy as np

from ... import arm, motion
from .types import GRIPPER_OPEN  # the opening that encodes as 1 (gripper_max)
from ...composite import CompositeSampler
from ...heuristic import HeuristicScorer
from ...registry import Domain, LearnedHooks, PromptHooks
from . import contact, facts, obstruction, options, prompts, refine, samplers, views
from . import execute as _execute
from .encoding import decode_pose, encode_pose, goal_variants, orientation_error_deg


def _key_label(action: options.Action) -> str:
    """The first sub-action of an option: its goal is what the network imagines."""
    return action.labels()[0]


def _key_goal(action: options.Action, X_imagined: np.ndarray) -> tuple[np.ndarray, float]:
    """Grasp / release pose under the imagined align pose (5 cm / 4 cm above it) and the gripper after it."""
    if action.kind == "pick":
        return refine.raised(X_imagined, -refine.PICK_ALIGN_UP), 0.05
    return refine.raised(X_imagined, -refine.PLACE_ALIGN_UP), GRIPPER_OPEN


def blocks_of(vocab) -> tuple[str, ...]:
    """The blocks a stacking vocabulary names (from its pick(b):align labels)."""
    return tuple(l[len("pick("):-len("):align")] for l in vocab if l.startswith("pick(") and l.endswith("):align"))


def _parse(data, source, seed, split="train"):
    from .problem import parse_stack
    return parse_stack(data, source, seed, split)


def _world(problem, render: bool = True):
    from .world import World
    return World(problem, render=render)


def _held_point(action, obs):
    """A place starts with its block between the fingers, at the tool centre point: not the place's target."""
    return np.asarray(obs.ee_pose[:3], float) if action.kind == "place" else None


def _refiner(world, stats, seed: int = 0, max_checks: int = motion.DEFAULT_MAX_CHECKS):
    return refine.OptionRefiner(world, arm.MotionPlanner(world, seed=seed, max_checks=max_checks), stats)


def _simulate(problem, plan, start_state=None):
    from .sim import simulate
    return simulate(problem, plan, start_state)


def _execute_option(world, state, steps, offset):
    from .run_option import execute_option
    return execute_option(world, state, steps, offset)


def _state_drift(world, predicted, observed):
    from .run_option import state_drift
    return state_drift(world, predicted, observed)


def _scene_differences(problem_names, problem):
    from .envelope import differences  # reads the training problem files only when a solve failed

    return differences(problem_names, problem)


def _scene_data(problem):
    from .problem_write import scene_data
    return scene_data(problem)


def _parse_option(text: str) -> options.Action:
    """'pick(red)' or 'place(red,on=blue)' (str of an Action) -> the Action."""
    import re
    m = re.fullmatch(r"pick\((\w+)\)|place\((\w+),on=(\w+)\)", text.strip())
    if m is None:
        raise ValueError(f"not a stacking option: {text!r}")
    return options.Action("pick", m[1]) if m[1] else options.Action("place", m[2], m[3])


def _pddl_model(problem):
    from .pddl import pddl_model  # unified-planning: only for --search pddl
    return pddl_model(problem)


def _expert(loader, config):
    from .expert import Expert
    return Expert(loader, config)


def _expert_config(**kw):
    from .expert import ExpertConfig
    return ExpertConfig(**kw)


def _skeleton_reason(problem) -> str:
    """Why PDDL skeletons suit a stacking problem: several surfaces, or blocks that start on blocks (a
    restacking); "" for the one-table worlds MCTS plans well."""
    from .problem_surfaces import start_stacked

    why = [f"{len(problem.surfaces)} surfaces"] if len(problem.surfaces) > 1 else []
    if start_stacked(list(problem.blocks)):
        why.append("blocks that start stacked")
    return ", ".join(why)


DOMAIN = Domain(
    name="stack",
    parse_problem=_parse,
    make_world=_world,
    symbolic_state=facts.symbolic_state,
    legal_actions=options.legal_actions,
    goal_reached=options.goal_reached,
    goal_progress=options.goal_progress,
    goal_facts=options.goal_facts,
    vocabulary=lambda problem: options.label_vocabulary(problem.possible_blocks, problem.surface_names),
    object_names=lambda problem: tuple(problem.possible_blocks),
    sampler_observation=samplers.sampler_observation,
    make_refiner=_refiner,
    timed=refine.timed,
    execute=_execute.execute,
    samplers={"geometric": lambda seed=0: samplers.GeometricGoalSampler(seed=seed),
              "uniform": lambda seed=0: samplers.UniformGoalSampler(seed=seed),
              "heuristic": lambda seed=0: CompositeSampler(samplers.GeometricGoalSampler(seed=seed), HeuristicScorer())},
    make_expert=_expert,
    expert_config=_expert_config,
    learned=LearnedHooks(key_label=_key_label, key_goal=_key_goal,
                         actions=lambda vocab: list(options.all_actions(blocks_of(vocab))),
                         encode_pose=encode_pose, decode_pose=decode_pose, gripper_max=GRIPPER_OPEN,
                         weights="weights/stack_hue/model.pt",
                         scene_differences=_scene_differences, can_follow=options.can_follow,
                         goal_variants=goal_variants,
                         orientation_error_deg=orientation_error_deg,
                         object_slots=views.OBJECT_SLOTS, visible_objects=views.visible_objects,
                         column_foot=views.column_foot, height_unit=views.HEIGHT_UNIT,
                         rest_heights=views.rest_heights, held_point=_held_point,
                         prompt=PromptHooks(roles=prompts.ROLES, key_roles=prompts.KEY_ROLES, role=prompts.role, option=prompts.option,
                                            alternatives=prompts.alternatives, colours=prompts.colours,
                                            prompt=prompts.prompt, goal_code=prompts.goal_code,
                                            option_goal=prompts.option_goal, parse_goal=prompts.parse_goal,
                                            prompt_dim=prompts.PROMPT_DIM, goal_dim=prompts.GOAL_DIM,
                                            option_goal_dim=prompts.OPTION_GOAL_DIM,
                                            prompt_rgb=prompts.PROMPT_RGB, goal_rgb=prompts.GOAL_RGB)),
    summary_noun="a stacking problem",
    object_noun="block",
    layout=lambda problem: {o.name: o.position[:2] for o in (*problem.blocks, *problem.obstacles)},
    simulate=_simulate,
    scene_data=_scene_data,
    parse_option=_parse_option,
    pddl_model=_pddl_model,
    skeleton_reason=_skeleton_reason,
    execute_option=_execute_option,
    state_drift=_state_drift,
    execution_noise=(0.018, 0.18),  # the expert's (expert.ExpertConfig)
    apply_option=options.apply,
    obstructions=obstruction.learned_obstructors,
)
