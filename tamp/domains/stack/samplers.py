"""The stacking domain's non-learned goal samplers (geometric: true block poses; uniform: none); a place
on a surface draws free spots on it (or the block's `at_pose` goal).

A sampler proposes, for a high-level `Action`, the k most likely *key goals* as TCP poses:
for pick(b) the grasp pose (TCP between the finger pads around the block), for place(b, on=t)
the release pose (add_to_stack: the held block's centre 6 cm above t's centre). The other
sub-action poses follow from the key goal (refine.py). `prior` ranks actions; `value`
estimates how likely the task is to succeed from here, in [0, 1].
"""
from __future__ import annotations

import numpy as np

from ...geometry import ee_pose_vector, pose_from_ee_vector, pose_matrix
from ...protocol import GoalProposal, Truth
from ...robot import DEFAULT_ARM, robot_description
from ...state import Observation, WorldState
from . import contact as physics
from . import facts
from .footprints import box_corners, footprint_gap
from .options import Action
from .types import GRIPPER_OPEN



def open_width(world) -> float:
    """The opening of a fully open command for the world's gripper: GRIPPER_OPEN, or its own full stroke when that is
    less (the Panda hand's 8 cm)."""
    return min(GRIPPER_OPEN, world.gripper_max)
STACK_OFFSET = 0.06  # m, held block centre above the target block's centre at add_to_stack
TOP_DOWN = np.diag([1.0, -1.0, -1.0])  # TCP z axis pointing down at the table


def sampler_observation(world, state: WorldState, prev_label: str = "none", image: bool = True) -> Observation:
    """What a planner hands a sampler: the camera image (skipped with image=False), the robot's
    own state and previous label; nothing of the scene (baselines get it as `Truth`)."""
    return Observation(world.render(state) if image else None, ee_pose_vector(world.fk(state.q)), state.gripper,
                       np.array(state.q), prev_label=prev_label)


def truth_of(world, state: WorldState) -> Truth:
    """The `Truth` of a state in a stacking world (for the baselines that read the scene)."""
    return Truth(state, facts.symbolic_state(world, state), world.problem)


def top_down(position, yaw: float) -> np.ndarray:
    """A TCP pose pointing straight down at `position`, turned by `yaw` about world z."""
    c, s = np.cos(yaw), np.sin(yaw)
    X = np.eye(4)
    X[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ TOP_DOWN
    X[:3, 3] = position
    return X


def yaw_of(X: np.ndarray) -> float:
    return float(np.arctan2(X[1, 0], X[0, 0]))


def _no_preference(obs: Observation) -> dict[Action, float]:
    """No prior: the planner spreads it uniformly over the legal options."""
    return {}


class GeometricGoalSampler:
    """Baseline that reads the true block poses (`truth.state`): top-down grasps on the block's
    four side pairs with small random yaw/offset noise, and places aligned with the target."""

    needs_image = False
    needs_truth = True

    def __init__(self, seed: int = 0, yaw_noise: float = 0.05, xy_noise: float = 0.003) -> None:
        self.rng = np.random.default_rng(seed)
        self.yaw_noise, self.xy_noise = yaw_noise, xy_noise

    def propose(self, obs: Observation, action: Action, k: int, *, truth: Truth) -> list[GoalProposal]:
        state, problem = truth.state, truth.problem
        spots = None  # a place on a surface: one spot per proposal
        if action.kind == "pick":
            B = state.object_poses[action.block]
            base_yaw, centre, gripper = yaw_of(B), B[:3, 3], 0.05
            if problem is not None and not problem.block(action.block).is_cube:  # a box is held at its top
                centre = centre + [0.0, 0.0, physics.grasp_dz(problem.block(action.block))]
            X_of = lambda yaw, c: top_down(c, yaw)
        else:
            grasp = state.grasp
            gripper = GRIPPER_OPEN
            # TCP pose that puts the held block at the desired pose: X_tcp = X_block @ inv(grasp).
            X_of = lambda yaw, c: pose_matrix(c, yaw) @ np.linalg.inv(grasp)
            if problem is not None and action.target in problem.surface_names:
                base_yaw, spots = surface_spots(problem, state, action.block, action.target, k, self.rng)
                if not spots:
                    return []
                centre = spots[0]
            else:
                T = state.object_poses[action.target]
                base_yaw, centre = yaw_of(T), T[:3, 3] + [0.0, 0.0, _stack_offset(problem, action)]
        # Each quarter turn is a distinct goal; order them by how little the wrist must turn.
        q_yaw = yaw_of(_current_tcp(obs))
        turns = sorted(range(4), key=lambda m: abs(_wrap(base_yaw + m * np.pi / 2 - q_yaw)))
        out = []
        for i in range(k):
            m = turns[i % 4]
            yaw = base_yaw + m * np.pi / 2 + (self.rng.uniform(-self.yaw_noise, self.yaw_noise) if i >= 4 else 0.0)
            c = np.array(centre if spots is None else spots[i % len(spots)], float)
            if i >= 4:
                c[:2] += self.rng.uniform(-self.xy_noise, self.xy_noise, 2)
            out.append(GoalProposal(pose=X_of(yaw, c), gripper=gripper, score=1.0 / (1 + i)))
        return out

    def prior(self, obs: Observation) -> dict[Action, float]:
        return _no_preference(obs)

    def value(self, obs: Observation) -> float:
        return 0.5


class UniformGoalSampler:
    """Weak baseline with no object knowledge: top-down poses drawn uniformly over the workspace."""

    needs_image = False

    def __init__(self, seed: int = 0, low=(-0.65, -0.3, 0.02), high=(-0.30, 0.3, 0.20)) -> None:
        self.rng = np.random.default_rng(seed)
        self.low, self.high = np.array(low), np.array(high)

    def propose(self, obs: Observation, action: Action, k: int) -> list[GoalProposal]:
        gripper = 0.05 if action.kind == "pick" else GRIPPER_OPEN
        return [GoalProposal(pose=top_down(self.rng.uniform(self.low, self.high), self.rng.uniform(-np.pi, np.pi)),
                             gripper=gripper, score=1.0 / k) for _ in range(k)]

    def prior(self, obs: Observation) -> dict[Action, float]:
        return _no_preference(obs)

    def value(self, obs: Observation) -> float:
        return 0.5


def _stack_offset(problem, action: Action) -> float:
    """Held block's centre above its target block's centre at add_to_stack: half their heights and 1 cm
    (STACK_OFFSET for the 5 cm cubes)."""
    if problem is None or not problem.surface_names:  # the worlds from before surfaces keep their offset
        return STACK_OFFSET
    extra = (problem.block(action.block).height + problem.block(action.target).height) / 2 - 0.05
    return STACK_OFFSET if abs(extra) < 1e-12 else STACK_OFFSET + extra


PLACE_DROP = STACK_OFFSET - 0.05  # m: a placed block is released this far above its support
SPOT_CLEARANCE = 0.02  # m: a spot on a surface keeps the block's footprint this far from every other object
SPOT_TRIES = 200
SPOT_REACH_UP = 0.03  # m above the goal tower's top a spot must be reachable top-down (the last block's align pose)


def goal_height_above(problem, block: str) -> float:
    """How tall the goal stacks on `block` (m): the goal's `on` chain resting on it, 0 when nothing does."""
    above = {bottom: top for top, bottom in problem.goal.on}
    height, seen = 0.0, {block}
    while block in above and above[block] not in seen:
        block = above[block]
        seen.add(block)
        height += problem.block(block).height
    return height


def reaches_top_down(position, yaw: float, turns: int = 4, arm=None) -> bool:
    """Whether the arm reaches the top-down tool pose at `position` turned by `yaw` or by one of its next
    `turns - 1` quarter turns (its IK, within the joint limits). `arm`: (robot description, X_world_base) of the
    problem's robot (`problem_arm`); None: the default arm at the origin."""
    robot, X_world_base = arm if arm is not None else (robot_description(DEFAULT_ARM), np.eye(4))
    return any(robot.inverse(top_down(np.asarray(position, float), yaw + m * np.pi / 2), X_world_base)
               for m in range(turns))


def reaches_from_above(centre, yaw: float, rises: tuple[float, ...] = (), turns: int = 2, arm=None) -> bool:
    """Whether one top-down grasp turn at `centre` (`yaw` or its next `turns - 1` quarter turns) reaches it and
    each of `rises` (m) above it: where a block can be picked, or put down and let go (`arm`: reaches_top_down's)."""
    x, y, z = centre
    return any(all(reaches_top_down((x, y, z + up), yaw + m * np.pi / 2, turns=1, arm=arm) for up in (0.0, *rises))
               for m in range(turns))


def problem_arm(problem) -> tuple:
    """(robot description, X_world_base) of a problem's robot: what the reach checks solve IK for."""
    return robot_description(problem.robot), np.array(problem.robot_base, float).reshape(4, 4)


def surface_spots(problem, state: WorldState, block: str, surface: str, k: int,
                  rng: np.random.Generator) -> tuple[float, list[np.ndarray]]:
    """Where to put `block` on `surface`: its `at_pose` goal when that lies on the surface, else up to `k`
    spots drawn uniformly on the top (seeded), SPOT_CLEARANCE from every other object's footprint, where the
    arm reaches top-down SPOT_REACH_UP above the goal tower the block will carry (when no spot is, the spots
    within its plain reach: 5 cm inside its reach band about its base); (the yaw to place at, the block centres at
    release)."""
    from .problem_parse import base_xy

    spec, s = problem.block(block), problem.surface(surface)
    z = s.top_z + spec.height / 2 + PLACE_DROP
    for g in problem.goal.at_pose:
        if g.object == block and problem.pose_surface(g) == surface:
            return g.yaw, [np.array([g.position[0], g.position[1], z])]
    yaw = s.yaw
    others = []
    for name, P in state.object_poses.items():
        if name != block and name != state.held:
            others.append(box_corners(P[:2, 3], yaw_of(P), problem.block(name).dims[:2]))
    others += [box_corners(o.position[:2], o.yaw, o.size[:2]) for o in problem.obstacles]
    margin = float(np.hypot(*spec.dims[:2])) / 2
    reach_z = s.top_z + spec.height + goal_height_above(problem, block) + SPOT_REACH_UP
    out, beyond = [], []  # spots where the goal tower stays in reach, and the others
    arm = problem_arm(problem)
    (near, far), (bx, by) = arm[0].reach, base_xy(arm)
    for _ in range(SPOT_TRIES):
        u, v = (rng.uniform(-(s.size[i] / 2 - margin), s.size[i] / 2 - margin) for i in (0, 1))
        c, sn = np.cos(s.yaw), np.sin(s.yaw)
        xy = np.array([s.center_xy[0] + c * u - sn * v, s.center_xy[1] + sn * u + c * v])
        if not near + 0.05 <= float(np.hypot(xy[0] - bx, xy[1] - by)) <= far - 0.05:
            continue
        mine = box_corners(xy, yaw, spec.dims[:2])
        reaches = reaches_top_down([xy[0], xy[1], reach_z], yaw, turns=2, arm=arm)
        taken = others + [c for _, c in (out if reaches else beyond)]  # each spot keeps clear of its kind too
        if all(footprint_gap(mine, o) >= SPOT_CLEARANCE for o in taken):
            (out if reaches else beyond).append((np.array([xy[0], xy[1], z]), mine))
            if len(out) >= k:
                break
    out = [spot for spot, _ in (out or beyond[:k])]
    return yaw, out


def _current_tcp(obs: Observation) -> np.ndarray:
    return pose_from_ee_vector(obs.ee_pose)


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)
