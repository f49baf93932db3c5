"""The physics model of a stacking scene for Drake's Simulator: its parameters, the plant (the problem's arm, table,
obstacles, free blocks, PD actuators) and the plan's timeline with its feed-forward."""
from __future__ import annotations

import functools

import numpy as np
from pydrake.geometry import ProximityProperties
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import MultibodyForces, PdControllerGains
from pydrake.systems.framework import DiagramBuilder
from pydrake.trajectories import PiecewisePolynomial

from ...robot import robot_description
from ...robot import RobotDescription
from ...simulation import contact_properties
from ...simulation import set_contact_properties as _set_contact
from .scene_models import add_block, add_obstacles, add_supports

# ---- physical parameters (documented in the module docstring and README) ----------------------
TIME_STEP = 0.004  # s, discrete SAP step: 2 ms gives the same verdicts on the default plan with its support
# moved 0, 1.5, 2 and 3 cm (stands, stands, stands, topples) at 1.8x the wall time; 8 ms topples the 2 cm one
BLOCK_MASS_KG = 0.1  # the block template's mass (a 5 cm wooden cube weighs ~0.09 kg)
BLOCK_FRICTION = (0.8, 0.6)  # static, dynamic (wood on wood / rubber pads)
PAD_FRICTION = (1.2, 1.0)  # finger pads (rubber)
TABLE_FRICTION = (0.6, 0.5)
BLOCK_HYDRO_MODULUS = 1.0e7  # Pa, compliant hydroelastic blocks (1e6 let a block 2 cm off its support's
# centre tip over after a 1 cm drop; 1e7 holds it, 1e8 is chaotic at the edge)
HUNT_CROSSLEY = 5.0  # s/m, hydroelastic dissipation
POINT_STIFFNESS = 2.0e4  # N/m, point contact of the arm links (fallback)
FINGER_KP, FINGER_KD = 4000.0, 40.0  # N/m, N s/m
SQUEEZE = 0.01  # m: a holding command closes this much below the block's width
GRIPPER_RAMP_S = 0.3  # s: the finger target moves to a new opening over this time
# The arm's joint PD gains, torque limits and finger force are its robot description's (`gains`, `max_effort`,
# `gripper.finger_force`; the UR5's: tamp/arm/ur5.py)

# ---- verdict thresholds ----------------------------------------------------------------------
CONTACT_LIMIT_N = 2.0  # arm or held block on an obstacle, the table or an untouched block
SLIP_M = 0.01  # held block moved this far in the tool frame: it slipped
GRASP_OFF_M = 0.02  # a block whose centre is farther than this from the closed TCP is not in the grasp
TOPPLE_DEG = 10.0  # a block tilted more than this has toppled
SETTLE_S = 1.0  # at most this long holding still after the plan
SETTLE_MIN_S = 0.2
SETTLE_SPEED = 0.01  # m/s (and 10x in rad/s): below this every block counts as at rest
FRAME_DT = 0.02  # s between recorded frames (the HTML recording); the checks run every TIME_STEP
# A block the plan never names that stands farther than this (xy) from every block it names and from every tool
# goal of the plan is welded where it stands: a blocks world's distractors resting on their tables were most of
# SAP's work (a 17-block distractors plan ran at 2.2x its simulated time). The arm and a held block still meet
# it with the contact limit's check; it cannot be pushed
BYSTANDER_M = 0.15


def _props(friction, *, compliant: float | None = None, rigid: bool = False,
           stiffness: float | None = None) -> ProximityProperties:
    return contact_properties(friction, dissipation=HUNT_CROSSLEY, point_stiffness=stiffness or POINT_STIFFNESS,
                              compliant_modulus=compliant, rigid=rigid)


def timeline(plan, start_q, start_gripper, block_sizes: dict, gripper_max: float):
    """Dense (t, q_arm, qd_arm, qdd_arm, finger joint target) of the whole plan, and step windows."""
    ts, qs, qds = [], [], []
    windows = []  # (t0, t1, step)
    t0 = 0.0
    for step in plan.steps:
        tr = step.trajectory
        t = t0 + np.asarray(tr.t, float)
        start = 1 if ts else 0
        if ts and t[0] <= ts[-1][-1] + 1e-9:
            t, q, qd = t[start:], np.asarray(tr.q)[start:], np.asarray(tr.qd)[start:]
        else:
            q, qd = np.asarray(tr.q), np.asarray(tr.qd)
        if len(t):
            ts.append(t)
            qs.append(q)
            qds.append(qd)
        windows.append((t0, t0 + tr.duration, step))
        t0 += tr.duration
    if ts:
        t, q, qd = np.concatenate(ts), np.concatenate(qs), np.concatenate(qds)
        keep = np.concatenate([[True], np.diff(t) > 1e-6])
        t, q, qd = t[keep], q[keep], qd[keep]
    else:  # an empty plan (the goal held from the start): the arm holds still while the scene settles
        t = np.zeros(0)
    if len(t) < 2:
        t = np.array([0.0, 0.1])
        q = np.array([start_q, start_q])
        qd = np.zeros((2, len(start_q)))
    arm = PiecewisePolynomial.CubicHermite(t, q.T, qd.T)
    # finger targets: piecewise linear ramps at each step's start
    g_t, g_v = [0.0], [start_gripper / 2]
    for (a, b, step) in windows:
        g = float(step.gripper)
        held = step_holds(step)
        if held is not None and g < gripper_max - 1e-3:
            g = min(g, block_sizes.get(held, g)) - SQUEEZE
        target = max(g, 0.0) / 2
        if abs(target - g_v[-1]) > 1e-9:
            g_t += [a + 1e-4 if a > g_t[-1] else g_t[-1] + 1e-4, a + GRIPPER_RAMP_S]
            g_v += [g_v[-1], target]
    return arm, (np.array(g_t), np.array(g_v)), windows, t0


def bystanders(problem, plan, start_poses: dict, held: str | None = None) -> set[str]:
    """The blocks of `start_poses` the plan never names, that stand BYSTANDER_M (xy) or farther from every block
    it names and from every tool goal of its steps, and that rest upright on a support surface, their whole
    footprint on it (a block stacked on another, or over an edge, stays free: it may fall by itself)."""
    named = {n for s in plan.steps for n in (s.action.block, getattr(s.action, "target", None)) if n}
    named |= {held} if held else set()
    near = [np.asarray(start_poses[n])[:2, 3] for n in named if n in start_poses]
    near += [np.asarray(s.goal)[:2, 3] for s in plan.steps]
    near = np.array(near).reshape(-1, 2)
    out = set()
    for n, X in start_poses.items():
        X = np.asarray(X)
        if n in named or (len(near) and np.linalg.norm(near - X[:2, 3], axis=1).min() < BYSTANDER_M):
            continue
        if rests_on_a_surface(problem, problem.block(n), X):
            out.add(n)
    return out


def rests_on_a_surface(problem, blk, X: np.ndarray) -> bool:
    """Upright (within 1 deg), its bottom within 2 mm of a support's top, its footprint's corners on that top."""
    if X[2, 2] < np.cos(np.radians(1.0)):
        return False
    half = np.hypot(*blk.dims[:2]) / 2
    return any(abs(X[2, 3] - blk.height / 2 - s.top_z) <= 0.002 and s.holds_xy(X[:2, 3], margin=half)
               for s in problem.supports)


def step_holds(step) -> str | None:
    """The block a step holds (or closes on): pick's close_gripper and lift, place's approach."""
    sub = step.label.split(":")[-1]
    if sub in ("close_gripper", "lift", "align_with_stack", "add_to_stack"):
        return step.action.block
    return None


class Sim:
    def __init__(self, problem, time_step: float = TIME_STEP, frozen: dict | None = None):
        """`frozen`: block -> world pose (4x4) of the blocks welded there (`bystanders`); the rest are free."""
        self.problem = problem
        self.robot_description = arm = robot_description(problem.robot)
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlant(
            MultibodyPlantConfig(time_step=time_step, discrete_contact_approximation="sap",
                                 contact_model="hydroelastic_with_fallback"), builder)
        parser = Parser(plant)
        robot = parser.AddModels(str(arm.model_file))[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(arm.base_link, robot),
                         RigidTransform(np.array(problem.robot_base, float).reshape(4, 4)))
        support_bodies = add_supports(parser, problem)  # support name -> body name ("table" -> "table_top")
        self.obstacle_bodies = [plant.GetBodyByName(o.name, inst) for o, inst in zip(problem.obstacles,
                                                                                       add_obstacles(parser, problem))]
        self.blocks = {}
        for blk in problem.blocks:
            self.blocks[blk.name] = plant.GetBodyByName(blk.name, add_block(parser, blk, BLOCK_MASS_KG))
            if frozen and blk.name in frozen:
                plant.WeldFrames(plant.world_frame(), self.blocks[blk.name].body_frame(),
                                 RigidTransform(np.asarray(frozen[blk.name], float)))
        self.frozen = set(frozen or ())
        supports = {name: plant.GetBodyByName(body) for name, body in support_bodies.items()}
        table = next(iter(supports.values()))
        self.table_body = table
        # contact properties (the planning World keeps the templates' defaults)
        for body in self.blocks.values():
            _set_contact(scene_graph, plant, body, _props(BLOCK_FRICTION, compliant=BLOCK_HYDRO_MODULUS))
        for body in supports.values():
            _set_contact(scene_graph, plant, body, _props(TABLE_FRICTION, rigid=True))
        for body in self.obstacle_bodies:
            _set_contact(scene_graph, plant, body, _props(TABLE_FRICTION, rigid=True))
        for name in arm.gripper.finger_bodies:
            _set_contact(scene_graph, plant, plant.GetBodyByName(name, robot), _props(PAD_FRICTION, rigid=True))
        # actuators: the arm's joints, then the fingers, PD-controlled (implicit in SAP)
        joints = [plant.GetJointByName(n, robot) for n in arm.joint_names]
        fingers = [plant.GetJointByName(n, robot) for n in arm.gripper.finger_joints]
        for j, kp, kd, lim in zip(joints, *arm.gains, arm.max_effort):
            a = plant.AddJointActuator(j.name(), j, float(lim))
            a.set_controller_gains(PdControllerGains(p=float(kp), d=float(kd)))
        for j in fingers:
            a = plant.AddJointActuator(j.name(), j, arm.gripper.finger_force)
            a.set_controller_gains(PdControllerGains(p=FINGER_KP, d=FINGER_KD))
        plant.Finalize()
        self.plant, self.scene_graph, self.builder, self.robot = plant, scene_graph, builder, robot
        self.joints, self.fingers = joints, fingers
        self.robot_bodies = set(plant.GetBodyIndices(robot))
        self.tcp = plant.GetFrameByName(arm.tcp_frame, robot)
        self.obstacle_names = {b.index(): b.name() for b in self.obstacle_bodies}  # for the every-step monitor
        self.block_names = {b.index(): n for n, b in self.blocks.items()}
        self.table_index = table.index()
        self.support_names = {body.index(): name for name, body in supports.items()}  # "table" for the one table
        self.geometry_bodies: dict = {}  # GeometryId -> BodyIndex, filled as contacts appear


@functools.lru_cache(maxsize=4)
def _control_plant(robot_model: RobotDescription):
    """The arm alone (its own model, no payload), parsed once per robot: what the feed-forward is computed on."""
    plant = MultibodyPlant(0.0)
    robot = Parser(plant).AddModels(str(robot_model.model_file))[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(robot_model.base_link, robot), RigidTransform())
    plant.Finalize()
    return plant, robot


def feedforward(robot_model: RobotDescription, arm: PiecewisePolynomial, times: np.ndarray) -> np.ndarray:
    """Inverse dynamics of the planned arm motion (gravity, inertia, Coriolis), clamped to the effort limits."""
    plant, robot = _control_plant(robot_model)
    ctx = plant.CreateDefaultContext()
    qi = [plant.GetJointByName(n, robot).position_start() for n in robot_model.joint_names]
    vi = [plant.GetJointByName(n, robot).velocity_start() for n in robot_model.joint_names]
    limit = np.asarray(robot_model.max_effort)
    d1, d2 = arm.derivative(1), arm.derivative(2)
    out = np.zeros((len(times), len(qi)))
    forces = MultibodyForces(plant)
    for k, t in enumerate(times):
        q = np.zeros(plant.num_positions())
        v = np.zeros(plant.num_velocities())
        a = np.zeros(plant.num_velocities())
        q[qi] = arm.value(t).ravel()
        v[vi] = d1.value(t).ravel()
        a[vi] = d2.value(t).ravel()
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        plant.CalcForceElementsContribution(ctx, forces)
        tau = plant.CalcInverseDynamics(ctx, a, forces)
        out[k] = np.clip(tau[vi], -limit, limit)
    return out
