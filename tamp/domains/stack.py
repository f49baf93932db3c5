"""The stacking domain (a UR5 stacks coloured blocks around an obstacle), behind the Domain interface.

Its modules keep their places (tamp.world, tamp.options, tamp.physics, tamp.skills, tamp.execute,
tamp.samplers, tamp.datagen.expert); this module only registers them, plus the pose encoding the
learned model uses for the tool (moved here from learned/pose.py so tamp needs no torch).
"""
from __future__ import annotations

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from .. import execute as _execute
from .. import motion, options, physics, samplers, skills
from . import Domain, LearnedHooks

FLIP = np.diag([1.0, -1.0, -1.0])
YAW_PERIOD = 0.5 * np.pi
YAW_LO = -0.25 * np.pi
GRIPPER_MAX = 0.085


def encode_pose(X: np.ndarray) -> np.ndarray:
    """(6,) float32: x, y, z, and roll, pitch, folded yaw of the top-down-relative rotation, over pi.

    Raw rpy of a top-down tool is degenerate (roll jumps between +pi and -pi), so the angles are
    the rpy of R_tcp @ diag(1, -1, -1), with the yaw folded by the grasp's symmetry, YAW_PERIOD =
    pi/2, into [-pi/4, pi/4): a parallel-jaw grasp of a cube at yaw, yaw + pi/2, yaw + pi ... closes
    on one pair of faces or the other, equally good. Unfolded, the demonstrations' goal yaws are
    bimodal (near 0 and -pi/2, whichever the expert chose) and a regression learns their mean, a
    diagonal grasp that fails; folded they are unimodal. `goal_variants` turns a folded goal back
    into both grasps.
    """
    R = np.asarray(X)[:3, :3] @ FLIP
    r, p, y = RollPitchYaw(RotationMatrix(R)).vector()
    y = (y - YAW_LO) % YAW_PERIOD + YAW_LO
    return np.array([*np.asarray(X)[:3, 3], r / np.pi, p / np.pi, y / np.pi], np.float32)


def goal_variants(X: np.ndarray) -> list[np.ndarray]:
    """A folded key goal as both grasps of the cube: as imagined, and turned by -YAW_PERIOD about
    the world z axis through the tool point."""
    c, s = np.cos(-YAW_PERIOD), np.sin(-YAW_PERIOD)
    Y = np.array(X, dtype=float)
    Y[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ Y[:3, :3]
    return [np.array(X, dtype=float), Y]


def decode_pose(v: np.ndarray) -> np.ndarray:
    """The 4x4 TCP pose of an encoded vector (inverse of encode_pose up to the yaw fold)."""
    v = np.asarray(v, float)
    X = np.eye(4)
    X[:3, :3] = RollPitchYaw(*(v[3:6] * np.pi)).ToRotationMatrix().matrix() @ FLIP
    X[:3, 3] = v[:3]
    return X


def _key_label(action: options.Action) -> str:
    """The first sub-action of an option: its goal is what the network imagines."""
    return action.labels()[0]


def _key_goal(action: options.Action, X_imagined: np.ndarray) -> tuple[np.ndarray, float]:
    """Grasp / release pose under the imagined align pose (5 cm / 4 cm above it) and the gripper after it."""
    if action.kind == "pick":
        return skills.raised(X_imagined, -skills.PICK_ALIGN_UP), 0.05
    return skills.raised(X_imagined, -skills.PLACE_ALIGN_UP), samplers.GRIPPER_OPEN


def blocks_of(vocab) -> tuple[str, ...]:
    """The blocks a stacking vocabulary names (from its pick(b):align labels)."""
    return tuple(l[len("pick("):-len("):align")] for l in vocab if l.startswith("pick(") and l.endswith("):align"))


def _parse(data, source, seed):
    from ..problem import stack_problem_from_dict
    return stack_problem_from_dict(data, source, seed)


def _world(problem, render: bool = True):
    from ..world import World
    return World(problem, render=render)


def _refiner(world, stats, seed: int = 0, time_limit: float = 1.0):
    return skills.OptionRefiner(world, motion.MotionPlanner(world, seed=seed), stats, time_limit=time_limit)


def _expert(loader, config):
    from ..datagen.expert import Expert
    return Expert(loader, config)


def _expert_config(**kw):
    from ..datagen.expert import ExpertConfig
    return ExpertConfig(**kw)


DOMAIN = Domain(
    name="stack",
    parse_problem=_parse,
    make_world=_world,
    symbolic_state=physics.symbolic_state,
    legal_actions=options.legal_actions,
    goal_reached=options.goal_reached,
    goal_progress=options.goal_progress,
    vocabulary=lambda problem: options.label_vocabulary(problem.block_names),
    object_names=lambda problem: tuple(problem.block_names),
    sampler_observation=samplers.sampler_observation,
    make_refiner=_refiner,
    timed=skills.timed,
    execute=_execute.execute,
    samplers={"geometric": lambda seed=0: samplers.GeometricGoalSampler(seed=seed),
              "uniform": lambda seed=0: samplers.UniformGoalSampler(seed=seed)},
    make_expert=_expert,
    expert_config=_expert_config,
    learned=LearnedHooks(key_label=_key_label, key_goal=_key_goal,
                         actions=lambda vocab: list(options.all_actions(blocks_of(vocab))),
                         encode_pose=encode_pose, decode_pose=decode_pose, gripper_max=GRIPPER_MAX,
                         weights="weights/model.pt", goal_variants=goal_variants),
    summary_noun="a stacking problem",
)
