"""Execution in physics: a navigation plan run in Drake's Simulator, with every collision reported.

`simulate(problem, plan, start_state)` builds a discrete `MultibodyPlant` (SAP solver, point contact) +
SceneGraph from the planning world's own models (`world.add_yard`: the Husky-sized base, the objects
and clutter, welded) and drives the base along the plan's timed path:

- the base (husky.sdf's 50 kg and inertia) rides on an x / y slider and a yaw hinge whose three
  PD-controlled actuators (SAP's implicit PD) track the path's timed poses and velocities, within the
  force and torque limits DRIVE_FORCE_N and DRIVE_TORQUE_NM; nothing is pushed (objects are welded);
- every simulation step, SceneGraph's penetration query between the base and everything else names
  the first contact deeper than TOUCH_M ("base touched clutter_2 at t=2.30 s during ... (0.4 cm deep,
  180 N)", the force the plant reports two steps later).

Success in physics: no contact, the base never more than TRACK_M off its planned path nor outside the
yard, the plan within the problem's episode time limit, and after HOLD_S of holding the last pose the
simulated base stands at a standoff pose of the goal object (the domain's goal in the simulated state).
"""
from __future__ import annotations

import math
import time

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, RevoluteJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ...geometry import pose_matrix
from ...simulation import PhysicsResult, body_of_geometry, contact_forces, contact_properties, set_contact_properties
from ...state import WorldState
from .task import BASE_JOINTS, at_object, standoff_error, wrap
from .world import add_yard

# ---- physical parameters (documented in the module docstring and README) ----------------------
TIME_STEP = 0.004  # s, discrete SAP step (4 mm of travel at the base's 1 m/s)
CARRIAGE_KG = 1.0  # each of the two light sliders (no geometry) that carry the base's x and y
DRIVE_FORCE_N = 600.0  # per planar axis (12 m/s^2 on 50 kg: the path's own accelerations need far less)
DRIVE_TORQUE_NM = 300.0  # about the vertical axis
DRIVE_KP, DRIVE_KD = 2.0e4, 2.0e3  # N/m, N s/m (and N m/rad, N m s/rad for yaw)
FRICTION = (0.6, 0.5)  # static, dynamic: base bumper on objects and clutter
POINT_STIFFNESS = 1.0e5  # N/m, point contact of the base and the objects
DISSIPATION = 5.0  # s/m, Hunt-Crossley

# ---- verdict thresholds ----------------------------------------------------------------------
TOUCH_M = 5e-4  # a penetration deeper than this between the base and anything is a collision
TRACK_M = 0.25  # the base further than this from its planned position could not follow it (on the domain's
# timing it lags < 1 cm, measured on 8 held-out yards; ~7 cm where a constant-speed timing reversed at once)
BROKEN_M = 0.01  # a step starting further than this from where the base is: a broken plan
HOLD_S = 0.5  # s holding the last pose after the plan, before reading the final state
CHECK_DT = 0.02  # s between recorded frames and tracking checks


def _timeline(plan) -> tuple[np.ndarray, np.ndarray, list]:
    """The whole plan's (t, [x, y, yaw unwrapped]) and each step's (t0, t1, step, first q)."""
    ts, qs, windows, t0 = [], [], [], 0.0
    for step in plan.steps:
        tr = step.trajectory
        t = t0 + np.asarray(tr.t, float)
        q = np.asarray(tr.q, float)
        windows.append((t0, t0 + float(tr.duration), step, np.asarray(tr.q[0], float)))
        ts.append(t)
        qs.append(q)
        t0 += float(tr.duration)
    t, q = np.concatenate(ts), np.concatenate(qs)
    keep = np.concatenate([[True], np.diff(t) > 1e-6])
    t, q = t[keep], q[keep]
    q[:, 2] = np.unwrap(q[:, 2])
    return t, q, windows


class _Sim:
    """The plant: yard models from the planning world, the base on an x-y-yaw chain of PD actuators."""

    def __init__(self, problem, time_step: float):
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlant(
            MultibodyPlantConfig(time_step=time_step, discrete_contact_approximation="sap", contact_model="point"),
            builder)
        robot = add_yard(plant, problem)
        base = plant.GetBodyByName("base_link", robot)
        small = SpatialInertia.SolidBoxWithMass(CARRIAGE_KG, 0.1, 0.1, 0.1)
        cx = plant.AddRigidBody("base_x_carriage", robot, small)
        cy = plant.AddRigidBody("base_y_carriage", robot, small)
        self.joints = [
            plant.AddJoint(PrismaticJoint("base_x", plant.world_frame(), cx.body_frame(), [1.0, 0.0, 0.0])),
            plant.AddJoint(PrismaticJoint("base_y", cx.body_frame(), cy.body_frame(), [0.0, 1.0, 0.0])),
            plant.AddJoint(RevoluteJoint("base_yaw", cy.body_frame(), base.body_frame(), [0.0, 0.0, 1.0])),
        ]
        for joint, limit in zip(self.joints, (DRIVE_FORCE_N, DRIVE_FORCE_N, DRIVE_TORQUE_NM)):
            actuator = plant.AddJointActuator(joint.name(), joint, limit)
            actuator.set_controller_gains(PdControllerGains(p=DRIVE_KP, d=DRIVE_KD))
        props = contact_properties(FRICTION, dissipation=DISSIPATION, point_stiffness=POINT_STIFFNESS)
        for body in [base] + [plant.GetBodyByName(o.name) for o in (*problem.objects, *problem.clutter)]:
            set_contact_properties(scene_graph, plant, body, props)
        plant.Finalize()
        self.plant, self.scene_graph, self.builder, self.robot = plant, scene_graph, builder, robot
        self.base_geometries = set(plant.GetCollisionGeometriesForBody(base))


def simulate(problem, plan, start_state: WorldState | None = None, *, time_step: float = TIME_STEP,
             record: bool = True) -> PhysicsResult:
    """Drive `plan` from `start_state` (default: the problem's start) in Drake's simulator; see the module doc."""
    wall0 = time.perf_counter()
    if start_state is None:
        x, y, yaw = problem.start_pose
        start_q = np.array([x, y, yaw])
    else:
        start_q = np.asarray(start_state.q, float)
    objects = {o.name: pose_matrix((o.position[0], o.position[1], 0.0), o.yaw) for o in problem.objects}
    t_path, q_path, windows = _timeline(plan)
    t_end = float(t_path[-1])

    def result(ok: bool, reason: str, sim_t: float, frames: list, force: float = 0.0) -> PhysicsResult:
        final = {n: np.round(P, 6) for n, P in objects.items()}
        return PhysicsResult(ok, reason, final, sim_t, time.perf_counter() - wall0, frames, force)

    q_prev = start_q
    for t0, _, step, q0 in windows:
        gap = float(np.linalg.norm(q0[:2] - q_prev[:2]))
        if gap > BROKEN_M:
            return result(False, f"{step.label} starts {gap:.2f} m away from where the base is (a broken plan)", t0, [])
        q_prev = np.asarray(step.trajectory.q[-1], float)

    sim = _Sim(problem, time_step)
    plant, builder = sim.plant, sim.builder
    # the desired [x, y, yaw, xd, yd, yawd]: the path's poses joined linearly (its own timing), held at the end
    t_knots = np.append(t_path, t_end + HOLD_S + 1.0)
    q_knots = np.vstack([q_path, q_path[-1]])
    path = PiecewisePolynomial.FirstOrderHold(t_knots, q_knots.T)
    source = builder.AddSystem(TrajectorySource(path, output_derivative_order=1))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(sim.robot))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ctx = simulator.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    start_yaw = q_path[0, 2] + wrap(start_q[2] - q_path[0, 2])
    sim.joints[0].set_translation(pctx, float(start_q[0]))
    sim.joints[1].set_translation(pctx, float(start_q[1]))
    sim.joints[2].set_angle(pctx, float(start_yaw))

    touched: list = []  # (t, other body name, depth) of the first contact

    def watch(root_context) -> EventStatus:
        query = plant.get_geometry_query_input_port().Eval(pctx)
        for pair in query.ComputePointPairPenetration():
            ids = {pair.id_A, pair.id_B}
            if len(ids & sim.base_geometries) == 1 and pair.depth > TOUCH_M:
                other = (ids - sim.base_geometries).pop()
                name = plant.get_body(body_of_geometry(plant, sim.scene_graph, other)).name()
                if not touched:
                    touched.append((root_context.get_time(), name, float(pair.depth)))
        return EventStatus.Succeeded()

    simulator.set_monitor(watch)
    simulator.Initialize()

    def q_now() -> np.ndarray:
        x, y, yaw = (j.GetOnePosition(pctx) for j in sim.joints)
        return np.array([x, y, wrap(yaw)])

    def force_on(name: str) -> float:
        body = plant.GetBodyByName(name).index()
        base = plant.GetBodyByName("base_link", sim.robot).index()
        return max([f for a, b, f in contact_forces(plant, sim.scene_graph, pctx) if {a, b} == {body, base}],
                   default=0.0)

    def label_at(when: float) -> str:
        if when > t_end:
            return "the final hold"
        return next(step.label for _, t1, step, _ in windows if when <= t1 + 1e-9)

    frames: list = [(0.0, WorldState(q=q_now(), object_poses=objects, joints=BASE_JOINTS))]
    t = 0.0
    (lx, ly), (hx, hy) = (-problem.yard[0] / 2, -problem.yard[1] / 2), (problem.yard[0] / 2, problem.yard[1] / 2)
    stop = t_end + HOLD_S
    while t < stop - 1e-9:
        target = min(t + CHECK_DT, stop)
        simulator.AdvanceTo(target)
        t = ctx.get_time()
        q = q_now()
        if record:
            frames.append((t, WorldState(q=q, object_poses=objects, joints=BASE_JOINTS)))
        if touched:
            # a discrete plant reports the contact forces of its last step: step on twice to see this contact's
            simulator.AdvanceTo(ctx.get_time() + 2 * time_step)
            tt, name, depth = touched[0]
            f = force_on(name)
            return result(False, f"base touched {name} at t={tt:.2f} s during {label_at(tt)} "
                          f"({100 * depth:.1f} cm deep, {f:.0f} N)", tt, frames, f)
        off = float(np.linalg.norm(path.value(t).ravel()[:2] - q[:2]))
        if off > TRACK_M:
            return result(False, f"the base fell {100 * off:.0f} cm off its path at t={t:.2f} s during {label_at(t)}",
                          t, frames)
        if not (lx <= q[0] <= hx and ly <= q[1] <= hy):
            return result(False, f"the base left the yard at t={t:.2f} s during {label_at(t)}", t, frames)
    if t_end > problem.episode_time_limit_s:
        return result(False, f"time out: {t_end:.1f} s > {problem.episode_time_limit_s:.0f} s", t, frames)
    q = q_now()
    goal = problem.goal.investigate
    if at_object(problem, q) != goal:
        d, f = standoff_error(problem, goal, q)
        return result(False, f"the simulated base ends off a standoff pose of {goal} (distance off by {d:+.2f} m, "
                      f"facing off by {math.degrees(f):.0f} deg)", t, frames)
    return result(True, "", t, frames)
