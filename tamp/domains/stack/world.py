"""The Drake model of a stacking problem: the arm and its gripper (the problem's robot description), table, blocks,
obstacles, collision checker, camera.

`World(problem)` builds the machinery once; every query takes a `WorldState` value, so one World
serves any number of states (search trees, datagen trials) without being rebuilt.
"""
from __future__ import annotations

import math
from contextlib import contextmanager
from typing import Iterator

import numpy as np
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.planning import RobotDiagramBuilder, SceneGraphCollisionChecker

from ...geometry import ee_pose_vector, pose_matrix
from ...robot import robot_description
from ...scene import add_camera, camera_pose, render_rgb
from ...state import Observation, WorldState
from .scene_models import add_block, add_obstacles, add_supports
from .types import Problem

HELD_MARGIN = 0.002  # m: the held block's collision box is this much smaller per face, so the
# block resting in the grasp (touching the table or its support) is not itself a collision.
PARK_Z = -5.0  # m: where a held block's free body is parked for collision queries


class World:
    """Evaluates WorldStates of one Problem: FK, IK, collision checks, camera images."""

    def __init__(self, problem: Problem, *, edge_step: float = 0.02, render: bool = True) -> None:
        self.problem = problem
        robot = self.robot_description = robot_description(problem.robot)
        self.joint_names = robot.joint_names  # the names of q's entries (the plan JSON and robot export name joints)
        self.gripper_max = robot.gripper.max_opening
        self.X_world_base = np.array(problem.robot_base, float).reshape(4, 4)
        self.viewer_camera = ((0.0, -0.9, 0.7), (-0.45, 0.0, 0.1))  # (position, target): the table, from the arm's right
        builder = RobotDiagramBuilder(time_step=0.0)
        plant = builder.plant()
        parser = Parser(plant)
        self.robot = parser.AddModels(str(robot.model_file))[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(robot.base_link, self.robot),
                         RigidTransform(self.X_world_base))
        self.support_bodies = add_supports(parser, problem)
        add_obstacles(parser, problem)
        self._block_bodies = {}
        for blk in problem.blocks:
            inst = add_block(parser, blk, 0.1)
            self._block_bodies[blk.name] = plant.GetBodyByName(blk.name, inst)
        plant.Finalize()

        self.camera_spec = problem.camera
        self.X_world_camera = camera_pose(problem.camera)
        self._sensor = None
        if render:
            self._sensor = add_camera(builder, problem.camera, self.X_world_camera, (0.05, 5.0), (0.06, 4.9))

        self.nq = plant.num_positions()
        self._arm_idx = np.array([plant.GetJointByName(n, self.robot).position_start()
                                  for n in robot.joint_names])
        self._finger_idx = np.array([plant.GetJointByName(n, self.robot).position_start()
                                     for n in robot.gripper.finger_joints])
        self._block_idx = {n: b.floating_positions_start() for n, b in self._block_bodies.items()}
        self._block_dims = {b.name: b.dims for b in problem.blocks}

        diagram = builder.Build()
        self.checker = SceneGraphCollisionChecker(
            model=diagram, robot_model_instances=[self.robot], edge_step_size=edge_step,
            env_collision_padding=0.0, self_collision_padding=0.0)
        self.diagram = self.checker.model()
        self.plant = self.diagram.plant()
        self._tcp_frame = self.plant.GetFrameByName(robot.tcp_frame, self.robot)
        # The held block's shape rides on the TCP's body (which has none of its own) and sits between the fingers
        # by design: it is no collision with them, whatever its size (`held_clearance`).
        for finger in robot.gripper.finger_bodies:
            self.checker.SetCollisionFilteredBetween(self._tcp_frame.body().index(),
                                                     self.plant.GetBodyByName(finger, self.robot).index(), True)
        self._held_key: tuple | None = None
        self.held_padding = -HELD_MARGIN  # m per face of the held block's box in the checker (`held_clearance`)
        self._render_context = self.diagram.CreateDefaultContext() if render else None
        self.edge_step = edge_step

    # ----- states -----------------------------------------------------------------------------
    def initial_state(self) -> WorldState:
        """The problem's start: arm at start_q, gripper open, blocks where the problem puts them."""
        p = self.problem
        return WorldState(q=np.array(p.start_q), gripper=p.start_gripper,
                          object_poses={b.name: pose_matrix(b.position, b.yaw) for b in p.blocks})

    def block_pose(self, state: WorldState, name: str) -> np.ndarray:
        """Current world pose of a block (the held one follows the tool)."""
        if name == state.held:
            return self.fk(state.q) @ state.grasp
        return np.array(state.object_poses[name])

    # ----- kinematics -------------------------------------------------------------------------
    def fk(self, q: np.ndarray) -> np.ndarray:
        """TCP pose in the world, 4x4 (the robot description's kinematics; equals the model's TCP frame)."""
        return self.robot_description.forward(q, self.X_world_base)

    def fk_model(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """Pose of a frame of the robot's model (default: its TCP frame) at arm configuration q, evaluated by Drake
        (slower; for checks)."""
        frame = frame or self.robot_description.tcp_frame
        ctx = self.plant.CreateDefaultContext()
        x = self.plant.GetPositions(ctx)
        x[self._arm_idx] = q
        self.plant.SetPositions(ctx, x)
        return self.plant.CalcRelativeTransform(ctx, self.plant.world_frame(),
                                                self.plant.GetFrameByName(frame, self.robot)).GetAsMatrix4()

    def ik(self, X_world_tcp: np.ndarray, q_near: np.ndarray | None = None) -> list[np.ndarray]:
        """Every IK solution within joint limits (the UR5: up to 8, closed form); see RobotDescription.inverse."""
        return self.robot_description.inverse(X_world_tcp, self.X_world_base, q_near=q_near)

    # ----- collisions -------------------------------------------------------------------------
    def positions(self, q: np.ndarray, state: WorldState, *, park_held: bool = True) -> np.ndarray:
        """Full plant position vector: arm q, fingers from state.gripper, every block's free pose.

        For collision queries the held block's body is parked far away and its shape rides on
        the TCP frame instead (see `sync_held`); for rendering it is drawn where it is held.
        """
        key = ("positions", park_held)
        base = state._cache.get(key)
        if base is None:
            base = np.zeros(self.nq)
            half = min(max(state.gripper, 0.0), self.gripper_max) / 2
            base[self._finger_idx] = half
            for name, start in self._block_idx.items():
                if name == state.held:
                    X = pose_matrix((0.0, 0.0, PARK_Z)) if park_held else self.fk(state.q) @ state.grasp
                else:
                    X = state.object_poses[name]
                quat = RotationMatrix(np.array(X[:3, :3])).ToQuaternion()
                base[start:start + 4] = quat.wxyz()
                base[start + 4:start + 7] = X[:3, 3]
            state._cache[key] = base
        x = base.copy()
        x[self._arm_idx] = q
        return x

    @contextmanager
    def held_clearance(self, gap: float) -> Iterator[None]:
        """Within it, collision queries give the held block its full size plus `gap` per face (not HELD_MARGIN
        less): for a transfer, which must keep the block that far from everything, so that the motion planner
        searches for such a path instead of finding one that the transfer's rule then refuses."""
        saved, self.held_padding = self.held_padding, float(gap)
        try:
            yield
        finally:
            self.held_padding = saved

    def sync_held(self, state: WorldState) -> None:
        """Attach the held block's box to the TCP frame in the checker (robot geometry), `held_padding` larger
        per face than the block."""
        key = None if state.held is None else (state.held, state.grasp.tobytes(), self.held_padding)
        if key == self._held_key:
            return
        self.checker.RemoveAllAddedCollisionShapes()
        if state.held is not None:
            sx, sy, sz = (d + 2 * self.held_padding for d in self._block_dims[state.held])
            self.checker.AddCollisionShapeToFrame("held", self._tcp_frame, Box(sx, sy, sz),
                                                  RigidTransform(np.array(state.grasp)))
        self._held_key = key

    def collision_free(self, q: np.ndarray, state: WorldState) -> bool:
        """True when arm, gripper and held block touch nothing (self, table, blocks, obstacles)."""
        self.sync_held(state)
        return bool(self.checker.CheckConfigCollisionFree(self.positions(q, state)))

    def colliding_pairs(self, q: np.ndarray, state: WorldState) -> list[tuple[str, str]]:
        """The pairs of bodies in contact at `q` (robot body first: 'left_finger', 'blocker'; a held block as
        'held <name>'), each once, sorted: what `collision_free` found, named (empty when it is free)."""
        self.sync_held(state)
        clearance = self.checker.CalcRobotClearance(self.positions(q, state), 1e-6)
        tcp = self._tcp_frame.body().index()

        def name(index) -> str:
            return f"held {state.held}" if index == tcp and state.held is not None else self.plant.get_body(index).name()

        pairs = {(name(r), name(o)) for r, o, d in zip(clearance.robot_indices(), clearance.other_indices(),
                                                       clearance.distances()) if d <= 0.0}
        return sorted(pairs)

    def edge_collision_free(self, q1: np.ndarray, q2: np.ndarray, state: WorldState) -> bool:
        """True when the straight joint-space segment q1 -> q2 is free, checked every `edge_step`."""
        self.sync_held(state)
        return bool(self.checker.CheckEdgeCollisionFree(self.positions(q1, state), self.positions(q2, state)))

    def step_collision_free(self, q1: np.ndarray, q2: np.ndarray, state: WorldState) -> bool:
        """`edge_collision_free` for the next segment of a path whose vertex q1 was already found free: the
        same configurations (q2, then every `edge_step` along the segment), less q1."""
        self.sync_held(state)
        c = self.checker
        x1, x2 = self.positions(q1, state), self.positions(q2, state)
        if not c.CheckConfigCollisionFree(x2):
            return False
        n = max(1, math.ceil(c.ComputeConfigurationDistance(x1, x2) / self.edge_step))
        return all(c.CheckConfigCollisionFree(c.InterpolateBetweenConfigurations(x1, x2, k / n)) for k in range(1, n))

    def within_limits(self, q: np.ndarray) -> bool:
        return self.robot_description.within_limits(q)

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
