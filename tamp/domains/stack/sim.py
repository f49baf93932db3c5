"""Execution in physics: a plan of the stacking domain run in Drake's Simulator (the run loop and its
monitors here; the plant and its parameters in `sim_build`, the final verdict in `sim_checks`).

`simulate(problem, plan, start_state)` builds a discrete `MultibodyPlant` (SAP solver) + SceneGraph
from the same models as the planning World (the arm's model file of its robot description, e.g.
tamp/models/ur5_gripper.urdf, the table, block and obstacle templates filled by `tamp.scene.fill_model`),
and runs the plan's timed joint trajectories on it:

- the arm's joints track the plan, fed one simulator step ahead, through the plant's implicit
  joint PD actuators (SAP's PD-controlled actuators, the robot description's `gains`), with an
  inverse-dynamics feed-forward of the planned motion (the arm's own model, no payload) and its torque
  limits (`max_effort`; the UR5's: 150 N m shoulder and elbow, 28 N m wrists), clamped on the sum;
- both fingers are PD-driven to half the step's gripper opening, less SQUEEZE when the step holds a
  block (so they press on it), with a force limit of the description's `gripper.finger_force` each;
- blocks are free bodies (mass BLOCK_MASS_KG, a uniform cube's inertia) with compliant
  hydroelastic contact (modulus BLOCK_HYDRO_MODULUS) and friction BLOCK_FRICTION, except the bystanders
  (`sim_build.bystanders`: never named by the plan, BYSTANDER_M or farther from every block it names and
  every tool goal, upright with their whole footprint on a support), welded where they stand, where the arm
  and a held block still meet them; the table, the
  obstacles and the finger pads are rigid hydroelastic, welded (fingers on their joints); arm links
  keep point contact (the fallback of `hydroelastic_with_fallback`).

Success in physics: every step ran without the held block slipping from the fingers (more than
SLIP_M in the tool frame), without the arm pressing on an obstacle, the table or a block other than
the option's block and target, and without the held block pressing on an obstacle, the table or a
block other than the one it works on (a pick's source: the table or the block it stood on; a
place's target) with more than CONTACT_LIMIT_N; contact and slip are checked after every simulator
step (TIME_STEP). After the plan the arm holds still while the scene settles (at least SETTLE_MIN_S,
at most SETTLE_S, until every block is slower than SETTLE_SPEED); a block still moving after SETTLE_S
fails the run, named with its speed. Then no block is tilted beyond TOPPLE_DEG, every placed block
stands on its target, the domain's goal holds in the symbolic state read from the simulated poses,
and the TCP is clear above the blocks under the open gripper (`execute.clear_of_blocks`).

`simulate_option(problem, plan, start_state)` runs one option's steps the same way (the same `Sim` plant,
the same `_Run` monitors) from any state, a held block included, lets the scene settle and returns the
state it leaves (the closed loop, run_option.py); a failed check there is a protective stop (a scene
still moving after SETTLE_S is returned as read, for the closed loop to compare with the plan).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ...geometry import pose_matrix
from ...simulation import PhysicsResult, contact_forces
from ...state import WorldState
from .contact import grasp_dz
from .facts import symbolic_state
from .sim_quiet import TOUCHING_SUBACTIONS, lockable
from .sim_build import (CONTACT_LIMIT_N, FRAME_DT, GRASP_OFF_M, SETTLE_MIN_S, SETTLE_S, SETTLE_SPEED, SLIP_M, TIME_STEP,
                        Sim, bystanders, feedforward, step_holds, timeline)
from .sim_checks import upright, verdict


class _Run:
    """A plan's steps running in a fresh simulator from a start state, with the monitors the verdict uses
    (contacts, slip, the grasp check); `simulate` and `simulate_option` both drive one."""

    def __init__(self, problem, plan, start_state: WorldState | None, time_step: float, settle_s: float,
                 record: bool, weld_bystanders: bool = True, fast: bool = False) -> None:
        self.problem, self.plan, self.record, self.fast = problem, plan, record, fast
        start_q = np.asarray(start_state.q if start_state is not None else problem.start_q, float)
        start_gripper = float(start_state.gripper if start_state is not None else problem.start_gripper)
        self.start_poses = ({n: np.asarray(P) for n, P in start_state.object_poses.items()} if start_state is not None
                            else {b.name: pose_matrix(b.position, b.yaw) for b in problem.blocks})
        sizes = {b.name: (b.size if b.is_cube else min(b.dims[:2])) for b in problem.blocks}  # widths to grip
        held = start_state.held if start_state is not None else None
        frozen = ({n: self.start_poses[n] for n in bystanders(problem, plan, self.start_poses, held)}
                  if weld_bystanders else {})
        sim = self.sim = Sim(problem, time_step, frozen)
        plant, builder = sim.plant, sim.builder
        robot = sim.robot_description
        self.gripper_max = robot.gripper.max_opening
        arm, (g_t, g_v), self.windows, t_end = timeline(plan, start_q, start_gripper, sizes, self.gripper_max)
        # desired state [q_arm, q_fingers, v_arm, v_fingers] sampled every 10 ms, one simulator step ahead of the
        # plan's clock: the discrete plant reads it at a step's start and its implicit PD reaches for it at the
        # step's end, so the plan's own time left the arm a step behind (joint speed x 4 ms: up to 9 mm at a held
        # block in a fast transfer, which then grazed a blocker the plan kept 1 mm clear; 0.2-0.4 mm with the lead)
        T = max(t_end, arm.end_time()) + settle_s + 0.5
        grid = np.arange(0.0, T + 0.01, 0.01)
        ta = np.clip(grid + time_step, arm.start_time(), arm.end_time())
        velocity = arm.derivative(1)  # once: each derivative() copies every segment of the plan's spline
        qa = np.stack([arm.value(t).ravel() for t in ta])
        va = np.stack([velocity.value(t).ravel() for t in ta])
        va[grid > arm.end_time()] = 0.0
        gf = np.interp(grid, g_t, g_v)
        self.grid, self.finger_target = grid, gf
        fingers = len(sim.fingers)
        xd = np.hstack([qa, np.repeat(gf[:, None], fingers, axis=1), va, np.zeros((len(grid), fingers))])
        ff = np.hstack([feedforward(robot, arm, ta), np.zeros((len(grid), fingers))])
        ff[grid > arm.end_time(), :robot.dof] = feedforward(robot, arm, [arm.end_time()])[0]
        self.src_x = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(grid, xd.T)))
        self.src_u = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(grid, ff.T)))
        builder.Connect(self.src_x.get_output_port(), plant.get_desired_state_input_port(sim.robot))
        builder.Connect(self.src_u.get_output_port(), plant.get_actuation_input_port(sim.robot))
        diagram = builder.Build()
        self.simulator = Simulator(diagram)
        ctx = self.simulator.get_mutable_context()
        self.pctx = pctx = plant.GetMyMutableContextFromRoot(ctx)
        for j, q in zip(sim.joints, start_q):
            j.set_angle(pctx, float(q))
        for j in sim.fingers:
            j.set_translation(pctx, start_gripper / 2)
        if start_state is not None and start_state.held is not None:  # the held block sits in the grasp
            X_tcp = plant.CalcRelativeTransform(pctx, plant.world_frame(), sim.tcp).GetAsMatrix4()
            self.start_poses[start_state.held] = X_tcp @ np.asarray(start_state.grasp)
        for name, body in sim.blocks.items():
            if name not in sim.frozen:
                plant.SetFreeBodyPose(pctx, body, RigidTransform(np.asarray(self.start_poses[name])))
        self.simulator.Initialize()
        self.held_rel = {}  # block -> its pose in the TCP frame when the grasp closed
        if start_state is not None and start_state.held is not None:  # an option that starts holding a block
            X_tcp, poses = self.read()
            self.held_rel[start_state.held] = np.linalg.inv(X_tcp) @ poses[start_state.held]
        self.placed = {}  # block -> target, for placements done
        self.frames: list = []
        self.max_contact = 0.0
        self.t = 0.0
        self.sim_t = 0.0
        self.time_step = time_step
        self.next_frame = 0.0
        self.checks = 0  # monitor checks run (one per simulator step)
        self.reruns = 0  # steps of the plan run again with every block free (a locked block was touched)
        self.locked_steps = 0  # simulator steps run with at least one block locked
        if fast:  # what the fast path locks and filters (sim_quiet); a full run needs none of it
            self._joints = {n: self._floating_joint(b) for n, b in sim.blocks.items() if n not in sim.frozen}
            self._static = ({i for i in sim.support_names} | set(sim.obstacle_names)
                            | {sim.blocks[n].index() for n in sim.frozen} | {plant.world_body().index()})
            self._static_geometries = [g for i in self._static
                                       for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))]
        self.still_moving: tuple[str, float] | None = None  # (block, speed m/s) when the settle ran out

    def read(self):
        plant, pctx = self.sim.plant, self.pctx
        X_tcp = plant.CalcRelativeTransform(pctx, plant.world_frame(), self.sim.tcp).GetAsMatrix4()
        poses = {n: plant.EvalBodyPoseInWorld(pctx, b).GetAsMatrix4() for n, b in self.sim.blocks.items()}
        return X_tcp, poses

    def in_tool_frame(self, block: str) -> np.ndarray:
        """The block's pose in the TCP frame now (4x4)."""
        plant = self.sim.plant
        return plant.CalcRelativeTransform(self.pctx, self.sim.tcp, self.sim.blocks[block].body_frame()).GetAsMatrix4()

    def joint_state(self) -> tuple[np.ndarray, float]:
        """The arm's joint angles and the gripper opening now."""
        q = np.array([j.get_angle(self.pctx) for j in self.sim.joints])
        return q, 2 * float(np.mean([j.get_translation(self.pctx) for j in self.sim.fingers]))

    def state_now(self, poses) -> WorldState:
        q, g = self.joint_state()
        return WorldState(q=q, gripper=g, object_poses=poses)

    def contact_pairs(self) -> list[tuple]:
        """(BodyIndex, BodyIndex, |force| N) of every contact now."""
        return contact_forces(self.sim.plant, self.sim.scene_graph, self.pctx, self.sim.geometry_bodies)

    def contacts(self, held: str | None, busy: set, held_may_touch: frozenset = frozenset(), pairs=None):
        """Largest force of an arm / held-block contact that is not allowed: (force, what, other). The arm
        may touch the blocks in `busy`; the held block only what `held_may_touch` names ("table" or blocks).
        `pairs`: the contacts now, when the caller has them (`contact_pairs`)."""
        sim = self.sim
        worst = (0.0, "", "")
        pairs = self.contact_pairs() if pairs is None else pairs
        held_body = sim.blocks[held].index() if held else None
        obstacles, blocks = sim.obstacle_names, sim.block_names
        for a, b, f in pairs:
            for me, other in ((a, b), (b, a)):
                arm_side = me in sim.robot_bodies
                if not (arm_side or me == held_body):
                    continue
                what = "arm" if arm_side else held
                if other in obstacles:
                    name = f"the {obstacles[other]}"
                elif other in sim.support_names:
                    support = sim.support_names[other]
                    if not arm_side and support in held_may_touch:
                        continue
                    name = "the table" if support == "table" else f"surface {support}"
                elif other in blocks:
                    if blocks[other] in (busy if arm_side else held_may_touch):
                        continue
                    name = blocks[other]
                else:
                    continue
                if f > worst[0]:
                    worst = (f, what, name)
        return worst

    def pick_source(self, block: str) -> str:
        """What `block` stands on now, read off the simulated poses: a block's name, or "table"."""
        _, poses = self.read()
        sym = symbolic_state(SimpleNamespace(problem=self.problem),
                             WorldState(q=np.zeros(self.sim.robot_description.dof), gripper=self.gripper_max,
                                        object_poses=poses))
        return sym.rests_on(block) or "table"

    def advance(self, during: str) -> None:
        """Advance the simulator to self.t; SolverDiverged (naming `during`) where Drake's contact solver fails."""
        try:
            self.simulator.AdvanceTo(self.t)
        except RuntimeError as err:
            if "failed to converge" not in str(err):
                raise
            raise SolverDiverged(f"Drake's contact solver (SAP) failed to converge at t={self.t:.2f} s during "
                                 f"{during}, at a {1000 * self.time_step:g} ms time step") from None

    def _next_tick(self) -> float:
        """The simulator's next step time after self.t (the discrete plant updates every time_step)."""
        return (np.floor(self.t / self.time_step + 1e-6) + 1) * self.time_step

    def run_steps(self) -> str:
        """Run every step, checking contact and slip after every simulator step; the first failure's reason, or "".
        With `fast`, each step first locks the blocks `sim_quiet.lockable` names; a step in which one of them is
        touched is run again from its start with every block free."""
        reason = ""
        action, works_on = None, frozenset()
        for (a, b, step) in self.windows:
            held = step_holds(step)
            sub = step.label.split(":")[-1]
            busy = {step.action.block} | ({step.action.target} if getattr(step.action, "target", None) else set())
            if step.action != action:  # a new option: what its held block may touch
                action = step.action
                other = action.target if action.target is not None else self.pick_source(action.block)
                works_on = frozenset({action.block, other})
            quiet = self.quiet_blocks((busy | works_on if sub in TOUCHING_SUBACTIONS else set()) | {held}) \
                if self.fast else set()
            while True:
                saved = self._save() if quiet else None
                filtered = self._lock(quiet)
                reason = self._run_window(b, step, held, sub, busy, works_on, quiet)
                self._unlock(quiet, filtered)
                if reason is not _TOUCHED:
                    break
                self._restore(saved)
                self.reruns += 1
                quiet = set()
            if reason:
                break
            if sub == "close_gripper" and held is not None:
                X_tcp, poses = self.read()
                rel = np.linalg.inv(X_tcp) @ poses[held]
                off = grasp_offset(self.problem, held, rel)
                if off > GRASP_OFF_M:
                    reason = f"the gripper closed beside {held} ({100 * off:.1f} cm off the TCP) at t={self.t:.1f} s"
                    break
                self.held_rel[held] = rel
            if sub == "open_gripper":
                self.held_rel.pop(step.action.block, None)
                self.placed[step.action.block] = step.action.target
        self.sim_t = self.t
        return reason

    def _run_window(self, b: float, step, held, sub: str, busy: set, works_on: frozenset, quiet: set):
        """Advance to the step's end `b`, checking after every simulator step; the failure's reason, "", or
        _TOUCHED when a block of `quiet` (locked) was touched by anything that moves."""
        quiet_bodies = {self.sim.blocks[n].index() for n in quiet}
        still = quiet_bodies | self._static if quiet else set()  # what a locked block may touch
        while self.t < b - 1e-9:
            self.t = min(self._next_tick(), b)
            self.advance(step.label)
            self.checks += 1
            pairs = self.contact_pairs()
            if quiet_bodies:
                self.locked_steps += 1
                for i, j, _ in pairs:
                    if (i in quiet_bodies and j not in still) or (j in quiet_bodies and i not in still):
                        return _TOUCHED
            f, what, other = self.contacts(held, busy, works_on, pairs)
            self.max_contact = max(self.max_contact, f)
            if f > CONTACT_LIMIT_N:
                who = "arm" if what == "arm" else f"{what} (held)"
                return f"{who} touched {other} ({f:.0f} N) at t={self.t:.2f} s during {step.label}"
            if held is not None and sub != "close_gripper" and held in self.held_rel:
                if np.linalg.norm(self.in_tool_frame(held)[:3, 3] - self.held_rel[held][:3, 3]) > SLIP_M:
                    return f"block {held} slipped from the gripper at t={self.t:.1f} s during {step.label}"
            if self.record and self.t >= self.next_frame - 1e-9:
                self.frames.append((self.t, self.state_now(self.read()[1])))
                self.next_frame = self.t + FRAME_DT
        return ""

    # ----- the fast path: blocks at rest locked through a step (sim_quiet) ---------------------------------
    def _floating_joint(self, body):
        plant = self.sim.plant
        return next(plant.get_joint(j) for j in plant.GetJointIndices(body.model_instance())
                    if plant.get_joint(j).child_body().index() == body.index())

    def quiet_blocks(self, keep_free: set) -> set[str]:
        """The free blocks that may be locked through the next step (`sim_quiet.lockable`)."""
        sim, plant = self.sim, self.sim.plant
        _, poses = self.read()
        free = [n for n in sim.blocks if n not in sim.frozen]
        speeds = {}
        for n in free:
            v = plant.EvalBodySpatialVelocityInWorld(self.pctx, sim.blocks[n])
            speeds[n] = (float(np.linalg.norm(v.translational())), float(np.linalg.norm(v.rotational())))
        names = {sim.blocks[n].index(): n for n in free}
        touching: dict[str, set] = {}
        for i, j, _ in self.contact_pairs():
            for me, other in ((i, j), (j, i)):
                if me in names and other not in self._static:
                    touching.setdefault(names[me], set()).add(names.get(other, "arm"))
        return lockable(self.problem, {n: poses[n] for n in free}, speeds, {k for k in keep_free if k},
                        touching, {n: poses[n] for n in sim.frozen})

    def _lock(self, quiet: set):
        """Lock `quiet`'s floating joints and filter their contacts with each other and with fixed bodies."""
        if not quiet:
            return None
        sim, plant = self.sim, self.sim.plant
        for n in quiet:
            self._joints[n].Lock(self.pctx)
        geometries = [g for n in quiet for g in plant.GetCollisionGeometriesForBody(sim.blocks[n])]
        manager = sim.scene_graph.collision_filter_manager(self._scene_context())
        return manager.ApplyTransient(CollisionFilterDeclaration().ExcludeWithin(
            GeometrySet(geometries + self._static_geometries)))

    def _unlock(self, quiet: set, filtered) -> None:
        for n in quiet:
            self._joints[n].Unlock(self.pctx)
        if filtered is not None:
            manager = self.sim.scene_graph.collision_filter_manager(self._scene_context())
            if manager.IsActive(filtered):
                manager.RemoveDeclaration(filtered)

    def _scene_context(self):
        return self.sim.scene_graph.GetMyMutableContextFromRoot(self.simulator.get_mutable_context())

    def _save(self):
        """What a step's rerun restores: the simulator's state and the monitors' counters."""
        return (self.simulator.get_context().Clone(), self.t, self.checks, self.max_contact, len(self.frames),
                self.next_frame)

    def _restore(self, saved) -> None:
        ctx, self.t, self.checks, self.max_contact, n_frames, self.next_frame = saved
        self.simulator.get_mutable_context().SetTimeStateAndParametersFrom(ctx)
        del self.frames[n_frames:]
        self.simulator.Initialize()

    def hold_still(self) -> None:
        """A protective stop: from now on the arm is commanded to stay where it is (the fingers keep
        their command), with the feed-forward of holding it there."""
        q, _ = self.joint_state()
        g = float(np.interp(self.t, self.grid, self.finger_target))
        n = len(self.sim.fingers)
        x = np.concatenate([q, np.full(n, g), np.zeros(len(q) + n)])
        self.src_x.UpdateTrajectory(PiecewisePolynomial.ZeroOrderHold([0.0, self.grid[-1] + 10.0],
                                                                      np.stack([x, x]).T))
        hold = PiecewisePolynomial.CubicHermite([0.0, 1.0], np.stack([q, q]).T, np.zeros((len(q), 2)))
        u = np.concatenate([feedforward(self.sim.robot_description, hold, [0.0])[0], np.zeros(n)])
        self.src_u.UpdateTrajectory(PiecewisePolynomial.ZeroOrderHold([0.0, self.grid[-1] + 10.0],
                                                                      np.stack([u, u]).T))

    def fastest_block(self) -> tuple[str, float, bool]:
        """The block moving fastest now: (name, speed in m/s, whether every block counts as at rest)."""
        plant, name, fastest, at_rest = self.sim.plant, "", 0.0, True
        for n, body in self.sim.blocks.items():
            v = plant.EvalBodySpatialVelocityInWorld(self.pctx, body)
            speed, spin = float(np.linalg.norm(v.translational())), float(np.linalg.norm(v.rotational()))
            at_rest = at_rest and speed < SETTLE_SPEED and spin < 10 * SETTLE_SPEED
            if max(speed, spin / 10) > fastest:
                name, fastest = n, max(speed, spin / 10)
        return name, fastest, at_rest

    def settle(self, settle_s: float) -> None:
        """Hold the last command until every block is at rest (at least SETTLE_MIN_S, at most settle_s);
        a scene still moving then is kept in `still_moving` (the block and its speed)."""
        t0, t_stop = self.t, self.t + settle_s
        self.still_moving = None
        while self.t < t_stop - 1e-9:
            self.t = min(self.t + 0.05, t_stop)
            self.advance("the settle")
            if self.t - t0 >= SETTLE_MIN_S and self.fastest_block()[2]:
                break
        else:
            name, speed, at_rest = self.fastest_block()
            self.still_moving = None if at_rest else (name, speed)
        self.sim_t = self.t
        if self.record:
            self.frames.append((self.t, self.state_now(self.read()[1])))


# whether simulate / simulate_option lock the blocks at rest through each step (sim_quiet): off by default until
# benchmarks/physics_fast.py's corpus shows the same verdict on every plan (docs/physics.md)
FAST = False
_TOUCHED = object()  # _run_window's answer when a locked block was touched: the fast path's premise broke


class SolverDiverged(RuntimeError):
    """Drake's SAP contact solver did not converge on a step: the run has no verdict at that time step."""


def simulate(problem, plan, start_state: WorldState | None = None, *, time_step: float = TIME_STEP,
             settle_s: float = SETTLE_S, record: bool = True, weld_bystanders: bool = True,
             retries: int = 1, fast: bool = FAST) -> PhysicsResult:
    """Run `plan` from `start_state` (default: the problem's start) in Drake's simulator; see the module doc.
    `weld_bystanders=False` leaves every block free (benchmarks/sim_bystanders.py measures the difference).
    Where the contact solver fails to converge, the run is repeated at half the time step (`retries` times);
    if it still fails, the plan is not verified and the reason says where the solver failed."""
    wall0 = time.perf_counter()
    run = _Run(problem, plan, start_state, time_step, settle_s, record, weld_bystanders, fast)
    try:
        reason = run.run_steps()
    except SolverDiverged as err:
        if retries > 0:
            finer = simulate(problem, plan, start_state, time_step=time_step / 2, settle_s=settle_s, record=record,
                             weld_bystanders=weld_bystanders, retries=retries - 1, fast=fast)
            return replace(finer, wall_s=time.perf_counter() - wall0)  # the failed run's time counts too
        reason, run.sim_t = f"{err}: the plan is not verified", run.t
    if not reason:
        run.settle(settle_s)
        X_tcp, poses = run.read()
        if run.still_moving is not None:
            name, speed = run.still_moving
            reason = f"{name} is still moving after the {settle_s:g} s settle ({100 * speed:.1f} cm/s)"
        else:
            reason = verdict(problem, plan, poses, X_tcp, run.placed, run.start_poses)
    _, poses = run.read()
    final = {n: np.round(P, 6) for n, P in poses.items()}
    return PhysicsResult(not reason, reason, final, run.sim_t, time.perf_counter() - wall0, run.frames,
                         run.max_contact)


@dataclass(eq=False)
class OptionRun:
    """One option run in the simulator: why it stopped early (or ""), the settled state it left, its frames."""

    reason: str
    state: WorldState
    sim_time_s: float
    wall_s: float
    frames: list = field(default_factory=list)
    max_contact_n: float = 0.0


def simulate_option(problem, plan, start_state: WorldState, *, time_step: float = TIME_STEP,
                    settle_s: float = SETTLE_S, record: bool = True, retries: int = 1, fast: bool = FAST) -> OptionRun:
    """Run one option's steps (`plan`) from `start_state` (a held block included) and let the scene settle;
    a failed check stops the arm where it is (a protective stop). The state left is read off the simulation:
    the arm, the gripper, every block's pose, and the held block with its measured grasp. A run where the
    contact solver fails to converge is repeated at half the time step, as in `simulate`; if it fails again,
    the reason says so and the state is the one where it failed."""
    wall0 = time.perf_counter()
    run = _Run(problem, plan, start_state, time_step, settle_s, record, fast=fast)
    try:
        reason = run.run_steps()
        if reason:
            run.hold_still()
        run.settle(settle_s)
    except SolverDiverged as err:
        if retries > 0:
            finer = simulate_option(problem, plan, start_state, time_step=time_step / 2, settle_s=settle_s,
                                    record=record, retries=retries - 1, fast=fast)
            return replace(finer, wall_s=time.perf_counter() - wall0)
        reason, run.sim_t = f"{err}: the option's outcome is unknown", run.t
    X_tcp, poses = run.read()
    q, g = run.joint_state()
    held = None
    candidates = ({start_state.held} | {s.action.block for s in plan.steps}) - set(run.placed) - {None}
    for name in sorted(candidates):  # a block still between closed fingers is held, with its measured grasp
        if grasp_offset(problem, name, np.linalg.inv(X_tcp) @ poses[name]) <= GRASP_OFF_M and g < run.gripper_max - 1e-3:
            held = name
    resting = {n: (P if n == held else upright(P)) for n, P in poses.items()}
    grasp = np.linalg.inv(X_tcp) @ poses[held] if held is not None else None
    state = WorldState(q=q, gripper=g, object_poses=resting, held=held, grasp=grasp)
    return OptionRun(reason, state, run.sim_t, time.perf_counter() - wall0, run.frames, run.max_contact)


def grasp_offset(problem, name: str, rel: np.ndarray) -> float:
    """How far (m) a block at `rel` in the tool frame lies from where a grasp holds it: the TCP for a cube, the
    TCP less `contact.grasp_dz` along the approach axis for a tall box (held at its top, its centre below)."""
    return float(np.linalg.norm(rel[:3, 3] - [0.0, 0.0, grasp_dz(problem.block(name))]))
