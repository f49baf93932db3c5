"""Refine a high-level option and its key goal into verified, time-parameterized sub-action steps.

pick(b) from a grasp pose G:       align (G + 5 cm up; free motion), grasp (straight descent),
                                   close_gripper (grasp rule), lift (straight up 10 cm).
place(b, on=t) from a release G:   align_with_stack (G + 4 cm up, so the block is 10 cm above t;
                                   free motion holding b), add_to_stack (descent to G, 6 cm),
                                   open_gripper (release rule; to RELEASE_CLEARANCE off the block's
                                   faces), align_with_stack_again (up 4 cm), done (up to 10 cm above G,
                                   opening fully: the arm is back clear).
The place's descent is guarded, as a robot's place is (it lowers the block until it nears what it lands on):
where G would release the block between GUARD_BELOW under and GUARD_ABOVE over its support's top, the descent
ends with the block's bottom GUARDED_DROP above that top instead, so a proposal's height matters only to the
approach. Near the edge of the arm's reach the approach and the rises are lower where the full heights leave it
(the *_FALLBACKS); a place's last rise that ends that low over the blocks then moves back toward the base until
the open gripper is clear of them (RETREATS), as a plan must end. A transfer is timed at TRANSFER_SPEED of the
arm's limits. A proposal is first judged by the grasp or release rules at its key goal: one they refuse
costs no motion call.
"""
from __future__ import annotations

import time
from contextlib import nullcontext
from dataclasses import dataclass, replace

import numpy as np

from ... import arm, motion
from ...plan import PlanStep, Refinement, SearchStats
from ...protocol import GoalProposal
from ...state import WorldState
from . import contact as physics
from . import facts
from .execute import HELD_OBSTACLE_GAP, carry_clear, clear_of_blocks, held_hits_obstacle, held_poses, is_transfer
from .options import Action, carry_limit
from .samplers import open_width
from .types import GRIPPER_OPEN

PICK_ALIGN_UP = 0.05
PICK_LIFT_UP = 0.10
PLACE_ALIGN_UP = 0.04
PLACE_DONE_UP = 0.10
# Near the edge of the arm's reach a rise or an approach height may leave it (the wrist stands higher than the
# tool; the top of a tower 0.5 m out is reached only from 3 cm above): an option then rises or approaches as far
# as these, the first the arm reaches (a free motion from there is planned and checked as usual).
PICK_LIFT_FALLBACKS = (0.06, 0.04, 0.03, 0.02)
PLACE_DONE_FALLBACKS = (0.07, PLACE_ALIGN_UP, 0.025)
PICK_ALIGN_FALLBACKS = (0.03, 0.02)
PLACE_ALIGN_FALLBACKS = (0.025, 0.015)
RETREATS = (0.06, 0.10, 0.14)  # m: a place whose last rise ends low over the blocks (a fallback) then moves back this
# far toward the base, the first that leaves the open gripper clear of them (a 3-block tower's top 0.55 m out)
GRIPPER_TIME_S = 0.5
GUARDED_DROP = 0.003  # m: a guarded place releases the block's bottom this far above its support's top. A carried
# block pivots a few degrees in the grasp; let go 1 cm up, it landed on an edge, leaned on a finger and followed it
# 2 cm as the fingers opened, and the rise pulled it over (4 of drake-tamp's test problems); 3 mm up it lands flat
GUARD_BELOW = 0.05  # m: a release this far inside the support (a block's height: a proposal that read its support
# a level low) still lands on it: the descent comes from above and stops at the guarded drop
GUARD_ABOVE = 0.06  # m: ... and one this far above it (the descent is 4 cm, plus the 3 cm drop a release allows)
RELEASE_CLEARANCE = 0.005  # m per side: a place opens the fingers only this far off the block's faces until the
# tool has risen clear of it, and fully after. In Drake's simulator a released block followed a finger along the
# table or its support for most of the finger's travel: 1.9 cm when opened to 8.5 cm, 0.4 cm to the block's
# width plus 1 cm (drake-tamp random 4_6_3_40, whose tower then toppled)
HEIGHT_MARGIN = 0.03  # m below the height limit, since the timed spline may leave the checked path a little
TRANSFER_SPEED = 0.5  # share of the arm's joint speed limit a transfer (a held block through free space) runs at,
# its acceleration limit scaled by the square (the same motion, slower). At full speed a carried 4.5 cm block
# pivoted up to 10 mm in the grasp in Drake's simulator and slipped or grazed a blocker (drake-tamp
# non_monotonic 3_3_1_22, clutter 3_6_2_14); at half speed it pivots up to 5 mm and both plans pass


def pick_rises() -> tuple[float, ...]:
    """The least heights a pick's tool takes above its grasp: its lowest approach and its lowest lift."""
    return PICK_ALIGN_FALLBACKS[-1], PICK_LIFT_FALLBACKS[-1]


def place_rises() -> tuple[float, ...]:
    """The least heights a place's tool takes above its release: its lowest approach and its lowest rises."""
    return PLACE_ALIGN_FALLBACKS[-1], PLACE_DONE_FALLBACKS[-1]


def arm_timing(robot, waypoints: np.ndarray, check=None) -> motion.Trajectory:
    """An arm motion's timed trajectory: Toppra within the robot description's velocity and acceleration limits."""
    return arm.time_parameterize(waypoints, vmax=robot.max_velocity, amax=robot.max_acceleration, check=check)


def transfer_timing(robot, waypoints: np.ndarray, check=None) -> motion.Trajectory:
    """A transfer's timed trajectory: Toppra at TRANSFER_SPEED of the robot description's limits."""
    return arm.time_parameterize(waypoints, vmax=robot.max_velocity * TRANSFER_SPEED,
                                 amax=robot.max_acceleration * TRANSFER_SPEED ** 2, check=check)


def hold(q: np.ndarray, duration: float = GRIPPER_TIME_S) -> motion.Trajectory:
    """Stand still at q (while the gripper opens or closes)."""
    q = np.asarray(q, float)
    return motion.Trajectory(np.array([0.0, duration]), np.array([q, q]), np.zeros((2, len(q))), method="hold")


def timed(step: PlanStep, world) -> PlanStep:
    """The step with its trajectory: a hold for gripper actions, Toppra on the path otherwise (a transfer at
    TRANSFER_SPEED) within the world's robot limits; the trajectory's own samples are certified in the step's start state too
    (`Trajectory.certified_in`), and a transfer's keep the carried block clear of everything
    (execute.carry_clear: a timed spline may swing it a few mm off the checked path)."""
    if step.trajectory is not None:
        return step
    if len(step.waypoints) == 1:
        return replace(step, trajectory=hold(step.waypoints[0]))
    check, transfer = None, is_transfer(step)
    if step.start_state is not None:
        check = lambda q: (arm.certify_path(world, q, step.start_state)  # noqa: E731
                           and (not transfer or carry_clear(world, step.start_state, q)))
    timing = transfer_timing if transfer else arm_timing
    trajectory = timing(world.robot_description, step.waypoints, check=check)
    return replace(step, trajectory=trajectory if check is None else replace(trajectory, certified_in=step.start_state))


def raised(X: np.ndarray, dz: float) -> np.ndarray:
    """The pose moved up by dz along world z."""
    Y = np.array(X, float)
    Y[2, 3] += dz
    return Y


def release_opening(spec, fully_open: float = GRIPPER_OPEN) -> float:
    """How far a place opens the gripper at the release: RELEASE_CLEARANCE off each face of the block (its
    narrower side), at most fully open."""
    opening = min(fully_open, min(spec.dims[:2]) + 2 * RELEASE_CLEARANCE)
    return round(float(opening), 6)  # 0.06, not 0.060000000000000005 (a file writes and reads back the former)


def align_height(world, G: np.ndarray, ups: tuple[float, ...], q_near: np.ndarray | None = None) -> float:
    """The first height in `ups` above G whose pose the arm reaches (an IK solution); the last one if none does
    (its motion then fails as any unreachable goal does)."""
    for up in ups[:-1]:
        if world.ik(raised(G, up), q_near=q_near):
            return up
    return ups[-1]


class OptionRefiner:
    """Turns (state, action, proposal) into motions with a motion planner; counts the work."""

    def __init__(self, world, planner: "arm.MotionPlanner", stats: SearchStats) -> None:
        self.world, self.planner, self.stats = world, planner, stats

    def refine(self, state: WorldState, action: Action, proposal: GoalProposal) -> Refinement:
        """All sub-actions of the option, or the first one that fails (typed motion errors become reasons)."""
        self._stage = ""
        try:
            if action.kind == "pick":
                return self._pick(state, action, proposal)
            return self._place(state, action, proposal)
        except motion.MotionError as err:
            return Refinement(False, f"{action}: {err}", kind=err.kind, stage=self._stage,
                              collision=getattr(err, "collision", None))

    def _failed(self, a: Action, out: physics.Outcome) -> Refinement:
        return Refinement(False, f"{a}: {out.reason}", kind=out.kind, stage=self._stage)

    # -- motions ---------------------------------------------------------------------------
    def _free(self, state: WorldState, X: np.ndarray) -> np.ndarray:
        t = time.perf_counter()
        self.stats.ik_calls += 1
        self.stats.motion_calls += 1
        # a held block is carried through free space: plan with the clearance the transfer's rule asks of it
        clearance = self.world.held_clearance(HELD_OBSTACLE_GAP) if state.held is not None else nullcontext()
        try:
            with clearance:
                path = self.planner.plan(state.q, X, state)
        finally:
            self.stats.motion_time_s += time.perf_counter() - t
        self._check_height(state, path.waypoints)
        return path.waypoints

    def _check_height(self, state: WorldState, waypoints: np.ndarray, step: float = 0.02) -> None:
        """A held block may not pass above the carry limit (options.carry_limit: the task's rule; execution checks it too), nor
        graze an obstacle or another block with its full size (execute.HELD_OBSTACLE_GAP; the checker's held box is smaller)."""
        if state.held is None:
            return
        limit = carry_limit(self.world.problem)
        qs = np.concatenate([a + np.linspace(0.0, 1.0, max(2, int(np.abs(b - a).max() / step) + 1))[:, None] * (b - a)
                             for a, b in zip(waypoints[:-1], waypoints[1:])])
        B = held_poses(self.world, state, qs)
        if B[:, 2, 3].max() > limit - HEIGHT_MARGIN:
            raise motion.MotionError(f"the path carries {state.held} above {limit:g} m "
                                     f"(less a {HEIGHT_MARGIN} m margin for the timed spline)", kind="carry_height")
        if not carry_clear(self.world, state, qs, B):
            hit = next(h for q in qs if (h := held_hits_obstacle(self.world, state.with_q(q), blocks=True)) is not None)
            raise motion.MotionError(f"the path brings {state.held} within "
                                     f"{1000 * HELD_OBSTACLE_GAP:.0f} mm of {hit}", kind="carry_clearance")

    def _line(self, state: WorldState, X: np.ndarray) -> np.ndarray:
        t = time.perf_counter()
        self.stats.ik_calls += 1
        self.stats.motion_calls += 1
        try:
            path = arm.cartesian_path(self.world, state.q, X, state)
        finally:
            self.stats.motion_time_s += time.perf_counter() - t
        return path.waypoints

    def _rise(self, state: WorldState, X_base: np.ndarray, ups: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
        """The straight rise to the first height in `ups` above X_base that the arm can follow (a lower one is
        tried only when a higher one leaves its reach); a rise to where the tool already is, a one-point path."""
        for up in ups[:-1]:
            try:
                return self._rise_to(state, raised(X_base, up))
            except motion.MotionError as err:
                if err.kind != "straight_line_ik":
                    raise
        return self._rise_to(state, raised(X_base, ups[-1]))

    def _rise_to(self, state: WorldState, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if np.linalg.norm(X[:3, 3] - self.world.fk(state.q)[:3, 3]) < 1e-4:
            return X, np.array([state.q])
        return X, self._line(state, X)

    def _step(self, action, label, goal, state, waypoints) -> PlanStep:
        """A step along `waypoints`. A transfer (a carried block through free space) is timed here as the plan will
        time it, and the samples execution checks are checked now: one whose block comes near an obstacle or block
        fails the option (certifying those samples waits for the plan, `timed`)."""
        step = PlanStep(action, label, np.array(goal), state.gripper, np.asarray(waypoints), start_state=state)
        if state.held is not None and len(step.waypoints) > 1 and is_transfer(step):
            try:
                transfer_timing(self.world.robot_description, step.waypoints,
                                check=lambda q: carry_clear(self.world, state, q))
            except motion.MotionError:
                raise motion.MotionError(f"no timing of the path keeps {state.held} {1000 * HELD_OBSTACLE_GAP:.0f} mm "
                                         "clear of obstacles and blocks", kind="carry_clearance") from None
        return step

    # -- options ---------------------------------------------------------------------------
    def _approach(self, s: WorldState, a: Action, G: np.ndarray,
                  ups: tuple[float, ...]) -> tuple[list[PlanStep], WorldState]:
        """The first two sub-actions of either option: free motion to the first height of `ups` above G that the
        arm reaches (`align_height`), then descend to G."""
        labels = a.labels()
        self.stats.ik_calls += 1
        X_align = raised(G, align_height(self.world, G, ups, q_near=s.q))
        self._stage = labels[0]
        wp = self._free(s, X_align)
        steps = [self._step(a, labels[0], X_align, s, wp)]
        s = s.with_q(wp[-1])
        self._stage = labels[1]
        wp = self._line(s, G)
        steps.append(self._step(a, labels[1], G, s, wp))
        return steps, s.with_q(wp[-1])

    def _refused_at_goal(self, s: WorldState, a: Action, G: np.ndarray) -> Refinement | None:
        """The option's grasp or release rules judged at the key goal itself, before any motion is planned
        to it: a proposal they refuse there fails them after the descent too (the descent ends at G)."""
        self._stage = a.labels()[2]
        if a.kind == "pick":
            out = physics.grasp_pose_refusal(self.world, s, a.block, G)
            return None if out is None else self._failed(a, out)
        out = physics.release(self.world, s, opened=open_width(self.world), X_tcp=G)
        if not out.ok:
            return self._failed(a, out)
        return self._wrong_support(a, out.state)

    def _wrong_support(self, a: Action, released: WorldState) -> Refinement | None:
        if facts.symbolic_state(self.world, released).rests_on(a.block) != a.target:
            return Refinement(False, f"{a}: {a.block} came to rest but not on {a.target}", kind="wrong_support",
                              stage=self._stage)
        return None

    def _pick(self, s: WorldState, a: Action, p: GoalProposal) -> Refinement:
        labels = a.labels()
        G = p.pose
        refused = self._refused_at_goal(s, a, G)
        if refused is not None:
            return refused
        steps, s = self._approach(s, a, G, (PICK_ALIGN_UP, *PICK_ALIGN_FALLBACKS))
        self._stage = labels[2]
        out = physics.grasp(self.world, s, a.block)
        if not out.ok:
            return self._failed(a, out)
        s = out.state
        steps.append(PlanStep(a, labels[2], np.array(G), s.gripper, np.array([s.q])))
        self._stage = labels[3]
        X_lift, wp = self._rise(s, self.world.fk(s.q), (PICK_LIFT_UP, *PICK_LIFT_FALLBACKS))
        steps.append(self._step(a, labels[3], X_lift, s, wp))
        return Refinement(True, steps=tuple(steps), end_state=s.with_q(wp[-1]))

    def _guarded(self, s: WorldState, a: Action, G: np.ndarray) -> np.ndarray:
        """G lowered or raised so that the held block's bottom ends GUARDED_DROP above what it would land on
        (`contact.support_under`), where it is within the guard's reach of it; otherwise G itself."""
        B = np.asarray(G, float) @ s.grasp
        top, support = physics.support_under(self.world, s, a.block, B)
        if not support:
            return G
        drop = B[2, 3] - self.world.problem.block(a.block).dims[2] / 2 - top
        if not -GUARD_BELOW <= drop <= GUARD_ABOVE or abs(drop - GUARDED_DROP) < 1e-6:
            return G
        return raised(G, GUARDED_DROP - drop)

    def _place(self, s: WorldState, a: Action, p: GoalProposal) -> Refinement:
        labels = a.labels()
        G = self._guarded(s, a, p.pose)
        refused = self._refused_at_goal(s, a, G)
        if refused is not None:
            return refused
        steps, s = self._approach(s, a, G, (PLACE_ALIGN_UP, *PLACE_ALIGN_FALLBACKS))
        self._stage = labels[2]
        out = physics.release(self.world, s, opened=release_opening(self.world.problem.block(a.block),
                                                                              open_width(self.world)))
        if not out.ok:
            return self._failed(a, out)
        s = out.state
        wrong = self._wrong_support(a, s)
        if wrong is not None:
            return wrong
        steps.append(PlanStep(a, labels[2], np.array(G), s.gripper, np.array([s.q])))
        rises = ((labels[3], (PLACE_ALIGN_UP, *PLACE_ALIGN_FALLBACKS)),
                 (labels[4], (PLACE_DONE_UP, *PLACE_DONE_FALLBACKS)))
        for label, ups in rises:
            self._stage = label
            X, wp = self._rise(s, G, ups)
            if label == labels[4]:
                X, wp = self._retreat(s, X, wp)
            steps.append(self._step(a, label, X, s, wp))
            s = s.with_q(wp[-1], gripper=open_width(self.world))  # risen clear of the block: the rest of the place opens fully
        return Refinement(True, steps=tuple(steps), end_state=s)

    def _retreat(self, s: WorldState, X: np.ndarray, wp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A place's last rise, and then, where it ended low (a fallback near the edge of reach) with the open
        gripper over the blocks, a straight move back toward the arm's base at that height (RETREATS) until the
        tool is clear of them (`execute.clear_of_blocks`, as a plan must end); the rise alone when it is clear
        or no retreat is reachable (the end check then refuses a plan that ends here)."""
        poses, problem = s.object_poses, self.world.problem
        if clear_of_blocks(X, poses, problem):
            return X, wp
        toward_base = self.world.X_world_base[:2, 3] - X[:2, 3]
        toward_base = toward_base / max(float(np.linalg.norm(toward_base)), 1e-9)
        end = s.with_q(wp[-1], gripper=open_width(self.world))  # the fingers open on the way: checked at their widest
        for back in RETREATS:
            Y = np.array(X)
            Y[:2, 3] += back * toward_base
            if not clear_of_blocks(Y, poses, problem):
                continue
            try:
                return Y, np.concatenate([wp, self._line(end, Y)[1:]])
            except motion.MotionError as err:
                if err.kind != "straight_line_ik":
                    raise
        return X, wp
