"""The Drake model of a navigation problem: a Husky-sized base on a PlanarJoint (x, y, yaw) in a yard
with four objects and clutter, a SceneGraphCollisionChecker and an overhead 64x64 RGB camera.

Like the stacking World (tamp.domains.stack.world), one NavWorld evaluates any number of WorldStates: q is the base pose
(x, y, yaw), the PlanarJoint's own three numbers (`task.BASE_JOINTS`); the objects never move.
"""
from __future__ import annotations

import logging
import math

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.tree import PlanarJoint
from pydrake.planning import RobotDiagramBuilder, SceneGraphCollisionChecker

from ...state import Observation, WorldState
from ...geometry import pose_matrix
from ...scene import add_camera, camera_pose, fill_model, render_rgb
from .task import BASE_JOINTS, pose6, pose_of_q
from .types import NavProblem

logging.getLogger("drake").setLevel(logging.WARNING)

EDGE_STEP = 0.02  # m (and rad) between collision checks along a straight segment of (x, y, yaw)


def _rgba(c) -> dict:
    return dict(r=float(c[0]), g=float(c[1]), b=float(c[2]), a=float(c[3]))


def husky_sdf(robot) -> str:
    """The base's SDF from tamp/models/husky.sdf, sized by the problem's robot spec."""
    L, W, H = robot.size
    r = robot.wheel_radius
    chassis_h = H - r
    return fill_model("husky.sdf", length=float(L), width=float(W), chassis_l=float(L - 0.02), chassis_w=float(W - 0.2),
                 chassis_h=float(chassis_h), chassis_z=float(r + chassis_h / 2 - 0.05),
                 top_l=float(0.6 * L), top_w=float(0.6 * (W - 0.2)), top_z=float(H - 0.04),
                 bumper_x=float(L / 2 - 0.03), wheel_x=float(L / 2 - r - 0.02), wheel_y=float(W / 2 - 0.05),
                 wheel_r=float(r), wheel_len=float(0.1),
                 collision_z=float(0.05 + (H - 0.05) / 2), collision_h=float(H - 0.05))


def object_sdf(o) -> str:
    """An object's SDF from its shape's template (cylinder: nav_cylinder.sdf, cone: nav_cone.sdf, box: obstacle.sdf)."""
    sx, sy, h = o.size
    x, y = o.position
    if o.shape == "cylinder":
        return fill_model("nav_cylinder.sdf", name=o.name, x=float(x), y=float(y), z=float(h / 2), yaw=float(o.yaw),
                     radius=float(sx / 2), height=float(h), lid_z=float(h / 2), lid_r=float(0.8 * sx / 2),
                     **_rgba(o.color))
    if o.shape == "cone":
        seg = (h - 0.04) / 3
        return fill_model("nav_cone.sdf", name=o.name, x=float(x), y=float(y), yaw=float(o.yaw), base=float(0.9 * sx),
                     h=float(seg), r1=float(0.42 * sx), r2=float(0.30 * sx), r3=float(0.18 * sx),
                     z1=float(0.04 + seg / 2), z2=float(0.04 + 1.5 * seg), z3=float(0.04 + 2.5 * seg),
                     radius=float(sx / 2), height=float(h), cz=float(h / 2), **_rgba(o.color))
    return fill_model("obstacle.sdf", name=o.name, x=float(x), y=float(y), z=float(h / 2), yaw=float(o.yaw),
                 sx=float(sx), sy=float(sy), sz=float(h), **_rgba(o.color))


def add_yard(plant, problem: NavProblem):
    """Add the problem's ground, base (not yet joined to the world), objects and clutter to `plant`;
    returns the base's model instance. The planning world and the simulator (sim.py) share it."""
    parser = Parser(plant)
    parser.AddModelsFromString(fill_model("ground.sdf", sx=float(problem.yard[0] + 2.0),
                                          sy=float(problem.yard[1] + 2.0), **_rgba(problem.ground_color)), "sdf")
    robot = parser.AddModelsFromString(husky_sdf(problem.robot), "sdf")[0]
    for o in problem.objects:
        parser.AddModelsFromString(object_sdf(o), "sdf")
    for c in problem.clutter:
        parser.AddModelsFromString(fill_model(
            "obstacle.sdf", name=c.name, x=float(c.position[0]), y=float(c.position[1]), z=float(c.position[2]),
            yaw=float(c.yaw), sx=float(c.size[0]), sy=float(c.size[1]), sz=float(c.size[2]), **_rgba(c.color)),
            "sdf")
    return robot


class NavWorld:
    """Evaluates WorldStates of one NavProblem: collision checks of the base, camera images."""

    def __init__(self, problem: NavProblem, *, render: bool = True, edge_step: float = EDGE_STEP) -> None:
        self.problem = problem
        builder = RobotDiagramBuilder(time_step=0.0)
        plant = builder.plant()
        self.robot = add_yard(plant, problem)
        base = plant.GetBodyByName("base_link", self.robot)
        self._joint = plant.AddJoint(PlanarJoint("base_planar", plant.world_frame(), base.body_frame(),
                                                 np.zeros(3)))
        plant.Finalize()

        self.camera_spec = problem.camera
        self.X_world_camera = camera_pose(problem.camera)
        self._sensor = None
        if render:
            self._sensor = add_camera(builder, problem.camera, self.X_world_camera, (0.1, 60.0), (0.11, 59.0))
        self.nq = plant.num_positions()
        self._idx = np.array([self._joint.position_start() + i for i in range(3)])
        diagram = builder.Build()
        self.checker = SceneGraphCollisionChecker(
            model=diagram, robot_model_instances=[self.robot], edge_step_size=edge_step,
            env_collision_padding=0.0, self_collision_padding=0.0)
        self.diagram = self.checker.model()
        self.plant = self.diagram.plant()
        self._render_context = self.diagram.CreateDefaultContext() if render else None
        self.edge_step = edge_step
        hx, hy = problem.yard[0] / 2, problem.yard[1] / 2
        self.bounds = ((-hx, -hy), (hx, hy))  # where the base's centre may go
        self.viewer_camera = ((0.0, -0.75 * max(problem.yard), 0.9 * max(problem.yard)), (0.0, 0.0, 0.0))

    # ----- states -----------------------------------------------------------------------------
    def initial_state(self) -> WorldState:
        """The robot at its start pose (q: the base's pose, `BASE_JOINTS`; no gripper); the objects where the
        problem puts them."""
        x, y, yaw = self.problem.start_pose
        return WorldState(q=np.array([x, y, yaw]), joints=BASE_JOINTS,
                          object_poses={o.name: pose_matrix((o.position[0], o.position[1], 0.0), o.yaw)
                                       for o in self.problem.objects})

    def fk(self, q: np.ndarray) -> np.ndarray:
        """The base's 4x4 pose at q (the robot's own pose; the shared code's "tool" pose)."""
        return pose_of_q(q)

    def positions(self, q: np.ndarray, state: WorldState | None = None, *, park_held: bool = True) -> np.ndarray:
        """The plant's position vector (x, y, yaw of the PlanarJoint) of q (x, y, yaw)."""
        if len(q) != 3:
            raise ValueError(f"a base configuration is (x, y, yaw), got {len(q)} numbers (a stored six-number one "
                             "is read through tamp.domains.navigate.task.migrate_q)")
        x = np.zeros(self.nq)
        x[self._idx] = q
        return x

    def in_bounds(self, q: np.ndarray) -> bool:
        (lx, ly), (hx, hy) = self.bounds
        return bool(lx <= q[0] <= hx and ly <= q[1] <= hy)

    # ----- collisions -------------------------------------------------------------------------
    def collision_free(self, q: np.ndarray, state: WorldState | None = None) -> bool:
        """True when the base's footprint box touches no object or clutter box."""
        return bool(self.checker.CheckConfigCollisionFree(self.positions(q)))

    def edge_collision_free(self, q1: np.ndarray, q2: np.ndarray, state: WorldState | None = None) -> bool:
        """True when the straight (x, y, yaw) segment q1 -> q2 is free, checked every `edge_step`."""
        a, b = np.array(q1, float), np.array(q2, float)
        b[2] = a[2] + ((b[2] - a[2] + math.pi) % (2 * math.pi) - math.pi)  # the short way round
        return bool(self.checker.CheckEdgeCollisionFree(self.positions(a), self.positions(b)))

    def colliders(self, q: np.ndarray) -> list[str]:
        """Names of the bodies the base touches at q (for failure messages)."""
        clearance = self.checker.CalcRobotClearance(self.positions(q), 0.0)
        return sorted({self.plant.get_body(o).name() for o, d in zip(clearance.other_indices(),
                                                                      clearance.distances()) if d < 0})

    # ----- camera -----------------------------------------------------------------------------
    def render(self, state: WorldState) -> np.ndarray:
        """The overhead camera's RGB image of the state, uint8 (H, W, 3)."""
        if self._render_context is None:
            raise RuntimeError("this NavWorld was built with render=False")
        return render_rgb(self.plant, self._sensor, self._render_context, self.positions(state.q))

    def observe(self, state: WorldState) -> Observation:
        """What a learned sampler sees: the image and the robot's own pose (ee_pose: its six numbers, `task.pose6`;
        q: x, y, yaw; no gripper)."""
        return Observation(image=self.render(state), ee_pose=pose6(state.q), gripper=None, q=np.array(state.q))
