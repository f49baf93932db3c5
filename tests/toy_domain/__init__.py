"""A toy domain written only against the documented `tamp.registry.Domain` interface: a point robot on
a plane drives along straight segments, around a disc obstacle, to one of two marks ("a", "b").

One option per mark, reach(mark), with the single label "reach(mark):move". No Drake world: the
world is plain numpy (straight-segment collision checks against the disc, a 64x64 overhead image).
Robot configurations are WorldState q vectors (x, y) with joints ("x", "y") and no gripper; the marks are its
`object_poses`. An observation's q is those two joints; only its `ee_pose`, the six-number pose a learned network
reads, pads the position to six (`pose6`).
It is not in the registry: problem files name it by its module path, ``domain: tests.toy_domain``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from tamp.datagen.records import Frame, Trial
from tamp.registry import Domain
from tamp.geometry import pose_matrix
from tamp.motion import Trajectory
from tamp.plan import ExecutionResult, Plan, PlanStep, Refinement, SearchStats
from tamp.protocol import GoalProposal, Truth
from tamp.schema import Where, expect_mapping, expect_str, get_field, number, vec
from tamp.state import Observation, WorldState
from tamp.types import CameraSpec

MARKS = ("a", "b")
TOP_KEYS = ("name", "domain", "plane", "start", "marks", "jitter", "obstacle", "tolerance", "episode_time_limit_s", "goal")
SPEED = 1.0  # m/s along a segment
STEP = 0.05  # m between waypoints of a segment
CAMERA = CameraSpec(target=(0.0, 0.0, 0.0), distance=5.0, pitch=-math.pi / 2, yaw=0.0, width=64, height=64)


# -- problem ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ToyProblem:
    """A plane (size, centred at the origin), a start, the marks (sampled), a disc and the goal mark."""

    name: str
    source: str
    seed: int
    plane: tuple[float, float]
    start: tuple[float, float]
    marks: tuple[tuple[str, tuple[float, float]], ...]
    obstacle: tuple[tuple[float, float], float]  # centre, radius
    tolerance: float
    goal: str  # the mark to reach
    episode_time_limit_s: float = 20.0
    camera: CameraSpec = CAMERA
    domain: str = "tests.toy_domain"

    def mark(self, name: str) -> np.ndarray:
        return np.array(dict(self.marks)[name])


def parse_problem(data: dict, source: str, seed: int) -> ToyProblem:
    """Validate a toy problem file and jitter its marks with `seed` (raises one-line ProblemErrors)."""
    root = Where(str(source))
    expect_mapping(data, root, TOP_KEYS, required=("marks", "goal"))
    plane = get_field(data, "plane", root, vec(2, positive=True), (4.0, 3.0))
    start = get_field(data, "start", root, vec(2), (-1.5, 0.0))
    jitter = get_field(data, "jitter", root, number(minimum=0.0), 0.0)
    tol = get_field(data, "tolerance", root, number(positive=True), 0.1)
    marks_w, ob_w, goal_w = root.at("marks"), root.at("obstacle"), root.at("goal")
    marks = expect_mapping(data["marks"], marks_w, MARKS, required=MARKS)
    ob = expect_mapping(data.get("obstacle", {}), ob_w, ("center", "radius"))
    center = get_field(ob, "center", ob_w, vec(2), (0.0, 0.0))
    radius = get_field(ob, "radius", ob_w, number(positive=True), 0.5)
    goal = get_field(expect_mapping(data["goal"], goal_w, ("reach",), required=("reach",)), "reach", goal_w,
                     expect_str, None)
    if goal not in MARKS:
        goal_w.at("reach").fail(f"unknown mark {goal!r} (marks: {', '.join(MARKS)})")
    rng = np.random.default_rng(int(seed))
    placed = []
    for name, where, xy in [("start", root.at("start"), start)] + [
            (m, marks_w.at(m), get_field(marks, m, marks_w, vec(2), None)) for m in MARKS]:
        margin = 0.0 if name == "start" else jitter
        if np.any(np.abs(xy) > np.array(plane) / 2 - margin):
            where.fail(f"{list(xy)} is not inside the plane (size {list(plane)}, less jitter {jitter:g})")
        if math.dist(xy, center) <= radius + margin:
            where.fail(f"{list(xy)} is inside the obstacle (centre {list(center)}, radius {radius:g})")
        if name != "start":
            placed.append((name, tuple(float(v) for v in np.array(xy) + rng.uniform(-jitter, jitter, 2))))
    return ToyProblem(name=get_field(data, "name", root, expect_str, "toy"), source=str(source), seed=int(seed),
                      plane=plane, start=start, marks=tuple(placed), obstacle=(center, radius), tolerance=tol,
                      goal=goal, episode_time_limit_s=get_field(data, "episode_time_limit_s", root, number(positive=True), 20.0))


# -- world -----------------------------------------------------------------------------------------

JOINTS = ("x", "y")


def q_of(xy) -> np.ndarray:
    return np.array([xy[0], xy[1]], dtype=float)


def pose6(q) -> np.ndarray:
    """The robot's position as the network's six numbers (x, y, z, roll, pitch, yaw)."""
    return np.array([q[0], q[1], 0.0, 0.0, 0.0, 0.0])


class ToyWorld:
    """Evaluates WorldStates of one ToyProblem: bounds, disc collisions of straight segments, images."""

    def __init__(self, problem: ToyProblem, render: bool = True) -> None:
        self.problem = problem

    def initial_state(self) -> WorldState:
        p = self.problem
        return WorldState(q=q_of(p.start), joints=JOINTS,
                          object_poses={m: pose_matrix((*p.mark(m), 0.0)) for m in MARKS})

    def segment_free(self, q1, q2) -> bool:
        """Whether the straight segment q1 -> q2 stays on the plane and clear of the disc."""
        a, b = np.asarray(q1, float)[:2], np.asarray(q2, float)[:2]
        half = np.array(self.problem.plane) / 2
        if np.any(np.abs(a) > half) or np.any(np.abs(b) > half):
            return False
        (c, r) = self.problem.obstacle
        d = b - a
        s = 0.0 if not d.any() else float(np.clip(np.dot(np.array(c) - a, d) / np.dot(d, d), 0.0, 1.0))
        return bool(np.linalg.norm(a + s * d - c) > r)

    def render(self, state: WorldState) -> np.ndarray:
        """Overhead 64x64 RGB uint8: ground, grey disc, red mark a, blue mark b, white robot."""
        w, h = self.problem.plane
        scale = 64 / max(w, h)
        ys, xs = np.mgrid[0:64, 0:64]
        px, py = (xs + 0.5) / scale - 32 / scale, 32 / scale - (ys + 0.5) / scale
        img = np.zeros((64, 64, 3), np.uint8)
        img[:] = (40, 90, 40)
        (cx, cy), r = self.problem.obstacle
        img[(px - cx) ** 2 + (py - cy) ** 2 <= r * r] = (128, 128, 128)
        marks = [(state.object_poses[m][:2, 3], c) for m, c in zip(MARKS, ((220, 30, 30), (40, 80, 220)))]
        for xy, color in marks + [(state.q[:2], (255, 255, 255))]:
            img[(np.abs(px - xy[0]) <= 1.5 / scale) & (np.abs(py - xy[1]) <= 1.5 / scale)] = color
        return img

    def observe(self, state: WorldState) -> Observation:
        return Observation(image=self.render(state), ee_pose=pose6(state.q), gripper=None, q=np.array(state.q))


# -- task model ------------------------------------------------------------------------------------

@dataclass(frozen=True, order=True)
class Reach:
    """The option reach(mark): drive straight to within the tolerance of the mark."""

    mark: str

    def __str__(self) -> str:
        return f"reach({self.mark})"

    def labels(self) -> tuple[str, ...]:
        return (f"reach({self.mark}):move",)


@dataclass(frozen=True)
class ToySymbolic:
    at: str | None  # the mark the robot is at, if any


def at_mark(problem: ToyProblem, q) -> str | None:
    return next((m for m in MARKS if math.dist(q[:2], problem.mark(m)) <= problem.tolerance), None)


def symbolic_state(world: ToyWorld, state: WorldState) -> ToySymbolic:
    return ToySymbolic(at_mark(world.problem, state.q))


def legal_actions(s: ToySymbolic) -> list[Reach]:
    return [Reach(m) for m in MARKS if m != s.at]


def sampler_observation(world: ToyWorld, state: WorldState, prev_label: str = "none",
                        image: bool = True) -> Observation:
    return Observation(world.render(state) if image else None, pose6(state.q), None, np.array(state.q),
                       prev_label=prev_label)


# -- refinement, timing, execution -----------------------------------------------------------------

def segment(q1, q2) -> np.ndarray:
    """Waypoints (N, 2) every STEP along the straight segment q1 -> q2, both ends included."""
    n = max(2, int(math.ceil(math.dist(q1[:2], q2[:2]) / STEP)) + 1)
    return np.linspace(np.asarray(q1, float), np.asarray(q2, float), n)


class Refiner:
    """(state, reach(m), proposal) -> a straight, disc-free move ending within the tolerance of m."""

    def __init__(self, world: ToyWorld, stats: SearchStats, seed: int = 0, max_checks: int | None = None) -> None:
        self.world, self.stats = world, stats

    def refine(self, state: WorldState, action: Reach, proposal: GoalProposal) -> Refinement:
        p, goal = self.world.problem, q_of(proposal.pose[:2, 3])
        off = math.dist(goal[:2], p.mark(action.mark))
        if off > p.tolerance:
            return Refinement(False, f"{action}: {off:.2f} m from mark {action.mark} (tolerance {p.tolerance:g} m)")
        self.stats.motion_calls += 1
        if not self.world.segment_free(state.q, goal):
            return Refinement(False, f"{action}: the straight segment leaves the plane or crosses the obstacle")
        step = PlanStep(action, action.labels()[0], np.array(proposal.pose), 0.0, segment(state.q, goal),
                        start_state=state)
        return Refinement(True, steps=(step,), end_state=state.with_q(goal))


def timed(step: PlanStep, world: ToyWorld | None = None) -> PlanStep:
    """The step with a constant-speed trajectory along its waypoints (at rest at both ends)."""
    w = step.waypoints
    t = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1) / SPEED)])
    qd = np.zeros_like(w)
    qd[1:-1] = (w[2:] - w[:-2]) / np.maximum(t[2:] - t[:-2], 1e-9)[:, None]
    return replace(step, trajectory=Trajectory(t, w, qd, method="constant_speed"))


def execute(world: ToyWorld, state: WorldState, plan: Plan) -> ExecutionResult:
    """Run the plan's trajectories; success when every segment is free, in time, and it ends at the goal."""
    frames, t, s = [(0.0, state)], 0.0, state
    for n, step in enumerate(plan.steps):
        traj = step.trajectory
        if math.dist(traj.q[0][:2], s.q[:2]) > 1e-6:
            return ExecutionResult(False, f"{step.label} starts away from the robot", s, frames, t, n)
        for i in range(1, len(traj.q)):
            if not world.segment_free(traj.q[i - 1], traj.q[i]):
                return ExecutionResult(False, f"contact with the obstacle during {step.label}", s, frames, t, n)
            s = s.with_q(traj.q[i])
            frames.append((t + float(traj.t[i]), s))
        t += traj.duration
    if t > world.problem.episode_time_limit_s:
        return ExecutionResult(False, f"time out: {t:.1f} s", s, frames, t, len(plan.steps))
    if at_mark(world.problem, s.q) != world.problem.goal:
        return ExecutionResult(False, f"ended away from mark {world.problem.goal}", s, frames, t, len(plan.steps))
    return ExecutionResult(True, "", s, frames, t, len(plan.steps))


# -- baselines and expert --------------------------------------------------------------------------

def _no_preference(obs: Observation) -> dict:
    return {}  # the planner spreads the prior uniformly over the legal options


class GeometricSampler:
    """The true mark first, then points on a ring at half the tolerance around it."""

    needs_image = False
    needs_truth = True

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def propose(self, obs: Observation, action: Reach, k: int, *, truth: Truth) -> list[GoalProposal]:
        centre = truth.state.object_poses[action.mark][:2, 3]
        r = 0.5 * truth.problem.tolerance
        pts = [centre] + [centre + r * np.array([math.cos(a), math.sin(a)])
                          for a in self.rng.uniform(0, 2 * math.pi, k - 1)]
        return [GoalProposal(pose_matrix((*p, 0.0)), 0.0, 1.0 / (1 + i)) for i, p in enumerate(pts)]

    def prior(self, obs: Observation) -> dict:
        return _no_preference(obs)

    def value(self, obs: Observation) -> float:
        return 0.5


class UniformSampler(GeometricSampler):
    """Points uniform over the plane, knowing nothing of the marks."""

    def propose(self, obs: Observation, action: Reach, k: int, *, truth: Truth) -> list[GoalProposal]:
        half = np.array(truth.problem.plane) / 2
        return [GoalProposal(pose_matrix((*self.rng.uniform(-half, half), 0.0)), 0.0, 1.0 / k) for _ in range(k)]


@dataclass(frozen=True)
class ToyExpertConfig:
    noise: float = 0.08  # m, uniform +-, on where each move really ends
    proposals: int = 4
    max_options: int = 3


class ToyExpert:
    """Random legal options, a random geometric proposal each, executed blind with end-point noise."""

    def __init__(self, loader, cfg: ToyExpertConfig | None = None) -> None:
        self.load, self.cfg = loader, cfg or ToyExpertConfig()

    def run(self, seed: int) -> Trial:
        world = ToyWorld(self.load(seed))
        rng, sampler = np.random.default_rng(seed), GeometricSampler(seed)
        trial, state, prev = Trial(seed=seed), world.initial_state(), "none"
        trial.observations.append((world.observe(state), state))
        for _ in range(self.cfg.max_options):
            sym = symbolic_state(world, state)
            if sym.at == world.problem.goal:
                trial.success = True
                return trial
            acts = legal_actions(sym)
            action = acts[rng.integers(len(acts))]
            props = sampler.propose(sampler_observation(world, state, image=False), action, self.cfg.proposals,
                                    truth=Truth(state, sym, world.problem))
            end = q_of(props[rng.integers(len(props))].pose[:2, 3] + rng.uniform(-self.cfg.noise, self.cfg.noise, 2))
            free = world.segment_free(state.q, end)
            start, label = len(trial.observations) - 1, action.labels()[0]
            trial.duration_s += math.dist(state.q[:2], end[:2]) / SPEED
            state = state.with_q(end) if free else state
            trial.observations.append((world.observe(state), state))
            trial.frames.append(Frame(label, prev, start, len(trial.observations) - 1))
            if not free:
                trial.failure, trial.reason = "contact", f"{action}: the move crosses the obstacle"
                return trial
            if at_mark(world.problem, state.q) != action.mark:
                trial.failure, trial.reason = "missed", f"{action}: ended outside the tolerance"
                return trial
            prev = label
        trial.success = symbolic_state(world, state).at == world.problem.goal
        if not trial.success:
            trial.failure, trial.reason = "planning", "goal not reached within the option budget"
        return trial


def vocabulary(problem: Any) -> tuple[str, ...]:
    return ("none",) + tuple(Reach(m).labels()[0] for m in MARKS)


DOMAIN = Domain(
    name="tests.toy_domain",
    parse_problem=parse_problem,
    make_world=ToyWorld,
    symbolic_state=symbolic_state,
    legal_actions=legal_actions,
    goal_reached=lambda s, goal: s.at == goal,
    goal_progress=lambda s, goal: 1.0 if s.at == goal else 0.0,
    vocabulary=vocabulary,
    object_names=lambda problem: MARKS,
    sampler_observation=sampler_observation,
    make_refiner=Refiner,
    timed=timed,
    execute=execute,
    samplers={"geometric": GeometricSampler, "uniform": UniformSampler},
    make_expert=ToyExpert,
    expert_config=lambda **kw: ToyExpertConfig(**kw),
    learned=None,
    summary_noun="a toy reaching problem",
)
