"""The Drake model of a problem: UR5 + gripper, table, blocks, obstacles, collision checker, camera.

`World(problem)` builds the machinery once; every query takes a `WorldState` value, so one World
serves any number of states (search trees, datagen trials) without being rebuilt.
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    Box,
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.planning import RobotDiagramBuilder, SceneGraphCollisionChecker
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from . import kinematics
from .state import Observation, WorldState
from .types import CameraSpec, Problem

logging.getLogger("drake").setLevel(logging.WARNING)  # one INFO line per checker context otherwise

MODELS = Path(__file__).resolve().parent.parent / "drake_models"
ROBOT_URDF = MODELS / "ur5_gripper.urdf"
GRIPPER_MAX = 0.085  # m, full opening of the parallel-jaw gripper
HELD_MARGIN = 0.002  # m: the held block's collision box is this much smaller per face, so the
# block resting in the grasp (touching the table or its support) is not itself a collision.
PARK_Z = -5.0  # m: where a held block's free body is parked for collision queries
RENDERER = "vtk"


def pose_matrix(position, yaw: float = 0.0) -> np.ndarray:
    """4x4 pose from a position and a yaw about world z."""
    X = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    X[:2, :2] = [[c, -s], [s, c]]
    X[:3, 3] = position
    return X


def ee_pose_vector(X: np.ndarray) -> np.ndarray:
    """(6,) xyz + roll, pitch, yaw of a 4x4 pose."""
    rpy = RollPitchYaw(RotationMatrix(X[:3, :3].copy())).vector()
    return np.concatenate([X[:3, 3], rpy])


def pose_from_ee_vector(v) -> np.ndarray:
    """4x4 pose of an (6,) xyz + roll, pitch, yaw vector (the inverse of ee_pose_vector)."""
    v = np.asarray(v, float)
    X = np.eye(4)
    X[:3, :3] = RollPitchYaw(*v[3:6]).ToRotationMatrix().matrix()
    X[:3, 3] = v[:3]
    return X


def camera_pose(spec: CameraSpec) -> np.ndarray:
    """Camera pose (Drake convention: z forward, x right, y down) aimed at spec.target.

    Angles follow pybullet's computeViewMatrixFromYawPitchRoll (the seed task's source): yaw 0
    looks along +y and yaw turns the view about world z, so the viewing heading is yaw + pi/2;
    negative pitch looks down (-90: straight down, image right along the heading turned by -90 deg).
    The camera stands `distance` back from the target.
    """
    heading = spec.yaw + np.pi / 2
    f = np.array([np.cos(spec.pitch) * np.cos(heading), np.cos(spec.pitch) * np.sin(heading), np.sin(spec.pitch)])
    right = np.array([np.sin(heading), -np.cos(heading), 0.0])  # = cross(f, z) normalised; defined at pitch +-90 too
    down = np.cross(f, right)
    X = np.eye(4)
    X[:3, 0], X[:3, 1], X[:3, 2] = right, down, f
    X[:3, 3] = np.asarray(spec.target) - spec.distance * f
    return X


def project_to_image(spec: CameraSpec, points) -> np.ndarray:
    """Pixel coordinates (u, v) of world points (N, 3) in the camera's image, (N, 2).

    Pinhole model of Drake's CameraInfo(width, height, fov_y): principal point at the image
    centre, u to the right and v down, pixel i spanning [i, i + 1). Points behind the camera
    come out mirrored; callers project only what the camera looks at.
    """
    X = camera_pose(spec)
    p = (np.asarray(points, float).reshape(-1, 3) - X[:3, 3]) @ X[:3, :3]  # camera frame
    focal = 0.5 * spec.height / np.tan(0.5 * spec.fov_y)
    return np.stack([0.5 * spec.width + focal * p[:, 0] / p[:, 2],
                     0.5 * spec.height + focal * p[:, 1] / p[:, 2]], axis=1)


def fill_model(template: str, **values) -> str:
    """A model template of drake_models/ with its {fields} filled (floats to 9 significant digits)."""
    text = (MODELS / template).read_text()
    return text.format(**{k: (f"{v:.9g}" if isinstance(v, float) else v) for k, v in values.items()})


def add_camera(builder: RobotDiagramBuilder, spec: CameraSpec, X_world_camera: np.ndarray,
               clipping: tuple[float, float], depth_range: tuple[float, float]) -> RgbdSensor:
    """A VTK-rendered RGB(-D) camera of `spec` at X_world_camera, wired to the builder's scene graph;
    `clipping` (near, far) and `depth_range` (inside it) in metres."""
    scene_graph = builder.scene_graph()
    scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams()))
    near, far = clipping
    core = RenderCameraCore(RENDERER, CameraInfo(spec.width, spec.height, spec.fov_y), ClippingRange(near, far),
                            RigidTransform())
    sensor = RgbdSensor(scene_graph.world_frame_id(), RigidTransform(X_world_camera), ColorRenderCamera(core, False),
                        DepthRenderCamera(core, DepthRange(*depth_range)))
    b = builder.builder()
    b.AddSystem(sensor)
    b.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


def render_rgb(plant, sensor: RgbdSensor, root_context, positions: np.ndarray) -> np.ndarray:
    """The sensor's RGB image, uint8 (H, W, 3), with the plant at `positions` in root_context."""
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root_context), positions)
    image = sensor.color_image_output_port().Eval(sensor.GetMyContextFromRoot(root_context))
    return np.array(image.data[:, :, :3], dtype=np.uint8)


class World:
    """Evaluates WorldStates of one Problem: FK, IK, collision checks, camera images."""

    def __init__(self, problem: Problem, *, edge_step: float = 0.02, render: bool = True) -> None:
        self.problem = problem
        self.X_world_base = np.eye(4)
        builder = RobotDiagramBuilder(time_step=0.0)
        plant = builder.plant()
        parser = Parser(plant)
        self.robot = parser.AddModels(str(ROBOT_URDF))[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", self.robot),
                         RigidTransform(self.X_world_base))
        t = problem.table
        parser.AddModelsFromString(fill_model(
            "table.sdf", cx=float(t.center_xy[0]), cy=float(t.center_xy[1]), cz=float(t.top_z - t.size[2] / 2),
            sx=float(t.size[0]), sy=float(t.size[1]), sz=float(t.size[2]),
            r=float(t.color[0]), g=float(t.color[1]), b=float(t.color[2]), a=float(t.color[3])), "sdf")
        for o in problem.obstacles:
            parser.AddModelsFromString(fill_model(
                "obstacle.sdf", name=o.name, x=float(o.position[0]), y=float(o.position[1]), z=float(o.position[2]),
                yaw=float(o.yaw), sx=float(o.size[0]), sy=float(o.size[1]), sz=float(o.size[2]),
                r=float(o.color[0]), g=float(o.color[1]), b=float(o.color[2]), a=float(o.color[3])), "sdf")
        self._block_bodies = {}
        for blk in problem.blocks:
            inst = parser.AddModelsFromString(fill_model(
                "block.sdf", name=blk.name, size=float(blk.size), inertia=float(0.1 * blk.size**2 / 6),
                r=float(blk.color[0]), g=float(blk.color[1]), b=float(blk.color[2]), a=float(blk.color[3])), "sdf")[0]
            self._block_bodies[blk.name] = plant.GetBodyByName(blk.name, inst)
        plant.Finalize()

        self.camera_spec = problem.camera
        self.X_world_camera = camera_pose(problem.camera)
        self._sensor = None
        if render:
            self._sensor = add_camera(builder, problem.camera, self.X_world_camera, (0.05, 5.0), (0.06, 4.9))

        self.nq = plant.num_positions()
        self._arm_idx = np.array([plant.GetJointByName(n, self.robot).position_start()
                                  for n in kinematics.JOINT_NAMES])
        self._finger_idx = np.array([plant.GetJointByName(n, self.robot).position_start()
                                     for n in ("left_finger_joint", "right_finger_joint")])
        self._block_idx = {n: b.floating_positions_start() for n, b in self._block_bodies.items()}
        self._block_size = {b.name: b.size for b in problem.blocks}

        diagram = builder.Build()
        self.checker = SceneGraphCollisionChecker(
            model=diagram, robot_model_instances=[self.robot], edge_step_size=edge_step,
            env_collision_padding=0.0, self_collision_padding=0.0)
        self.diagram = self.checker.model()
        self.plant = self.diagram.plant()
        self._tcp_frame = self.plant.GetFrameByName("tool_tcp", self.robot)
        self._held_key: tuple | None = None
        self._render_context = self.diagram.CreateDefaultContext() if render else None
        self.edge_step = edge_step

    # ----- states -----------------------------------------------------------------------------
    def initial_state(self) -> WorldState:
        """The problem's start: arm at start_q, gripper open, blocks where the problem puts them."""
        p = self.problem
        return WorldState(q=np.array(p.start_q), gripper=p.start_gripper,
                          block_poses={b.name: pose_matrix(b.position, b.yaw) for b in p.blocks})

    def block_pose(self, state: WorldState, name: str) -> np.ndarray:
        """Current world pose of a block (the held one follows the tool)."""
        if name == state.held:
            return self.fk(state.q) @ state.grasp
        return np.array(state.block_poses[name])

    # ----- kinematics -------------------------------------------------------------------------
    def fk(self, q: np.ndarray) -> np.ndarray:
        """TCP pose in the world, 4x4 (closed form; equals the Drake model's `tool_tcp` frame)."""
        return kinematics.tcp_forward(q, self.X_world_base)

    def fk_model(self, q: np.ndarray, frame: str = "tool_tcp") -> np.ndarray:
        """Pose of a frame of our URDF at arm configuration q, evaluated by Drake (slower; for checks)."""
        ctx = self.plant.CreateDefaultContext()
        x = self.plant.GetPositions(ctx)
        x[self._arm_idx] = q
        self.plant.SetPositions(ctx, x)
        return self.plant.CalcRelativeTransform(ctx, self.plant.world_frame(),
                                                self.plant.GetFrameByName(frame, self.robot)).GetAsMatrix4()

    def ik(self, X_world_tcp: np.ndarray, q_near: np.ndarray | None = None) -> list[np.ndarray]:
        """All closed-form IK solutions within joint limits (up to 8); see kinematics.tcp_inverse."""
        return kinematics.tcp_inverse(X_world_tcp, self.X_world_base, q_near=q_near)

    # ----- collisions -------------------------------------------------------------------------
    def positions(self, q: np.ndarray, state: WorldState, *, park_held: bool = True) -> np.ndarray:
        """Full plant position vector: arm q, fingers from state.gripper, every block's free pose.

        For collision queries the held block's body is parked far away and its shape rides on
        the TCP frame instead (see `_sync_held`); for rendering it is drawn where it is held.
        """
        key = ("positions", park_held)
        base = state._cache.get(key)
        if base is None:
            base = np.zeros(self.nq)
            half = min(max(state.gripper, 0.0), GRIPPER_MAX) / 2
            base[self._finger_idx] = half
            for name, start in self._block_idx.items():
                if name == state.held:
                    X = pose_matrix((0.0, 0.0, PARK_Z)) if park_held else self.fk(state.q) @ state.grasp
                else:
                    X = state.block_poses[name]
                quat = RotationMatrix(np.array(X[:3, :3])).ToQuaternion()
                base[start:start + 4] = quat.wxyz()
                base[start + 4:start + 7] = X[:3, 3]
            state._cache[key] = base
        x = base.copy()
        x[self._arm_idx] = q
        return x

    def _sync_held(self, state: WorldState) -> None:
        """Attach the held block's box to the TCP frame in the checker (robot geometry)."""
        key = None if state.held is None else (state.held, state.grasp.tobytes())
        if key == self._held_key:
            return
        self.checker.RemoveAllAddedCollisionShapes()
        if state.held is not None:
            s = self._block_size[state.held] - 2 * HELD_MARGIN
            self.checker.AddCollisionShapeToFrame("held", self._tcp_frame, Box(s, s, s),
                                                  RigidTransform(np.array(state.grasp)))
        self._held_key = key

    def collision_free(self, q: np.ndarray, state: WorldState) -> bool:
        """True when arm, gripper and held block touch nothing (self, table, blocks, obstacles)."""
        self._sync_held(state)
        return bool(self.checker.CheckConfigCollisionFree(self.positions(q, state)))

    def edge_collision_free(self, q1: np.ndarray, q2: np.ndarray, state: WorldState) -> bool:
        """True when the straight joint-space segment q1 -> q2 is free, checked every `edge_step`."""
        self._sync_held(state)
        return bool(self.checker.CheckEdgeCollisionFree(self.positions(q1, state), self.positions(q2, state)))

    def within_limits(self, q: np.ndarray) -> bool:
        return kinematics.within_limits(q)

    # ----- camera -----------------------------------------------------------------------------
    def render(self, state: WorldState) -> np.ndarray:
        """The camera's RGB image of the state, uint8 (H, W, 3)."""
        if self._render_context is None:
            raise RuntimeError("this World was built with render=False")
        return render_rgb(self.plant, self._sensor, self._render_context,
                          self.positions(state.q, state, park_held=False))

    def observe(self, state: WorldState) -> Observation:
        """What a learned sampler sees: the camera image and the robot's own state."""
        return Observation(image=self.render(state), ee_pose=ee_pose_vector(self.fk(state.q)),
                           gripper=state.gripper, q=np.array(state.q))
