"""A user's own arm from its URDF: the joints between the base link and the TCP frame with the limits the file
gives, forward kinematics and numerical IK by Drake (`InverseKinematics` from several seeded starts), and the
gripper the user names. The result is a `RobotDescription` like the shipped arms', registered under a name that a
problem file's `robot: {model: NAME}` then uses (`tamp.robot.register_robot`).

    from tamp.arm.urdf_arm import description_from_urdf
    from tamp.robot import register_robot
    register_robot("my_panda", description_from_urdf("tamp/models/panda/panda.urdf", base_link="panda_link0",
                   tcp_frame="panda_hand_tcp", finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
                   finger_bodies=("panda_leftfinger", "panda_rightfinger")))

Numerical IK is slower than a closed form (milliseconds a solve, `ik_starts` solves a pose) and finds the
solutions its starts lead to, not provably all; the shipped arms use closed forms.

Where a problem's blocks may stand around the base follows from the model unless given: the reach band runs from 0
out to the chain's length (the first joint's distance from the base's axis, then joint origin to joint origin and on
to the TCP frame, with a prismatic joint's travel: no configuration puts the TCP farther from the axis; a loose
bound, the Panda's file gives 1.09 m where its published reach is 855 mm), and the base's keep-out is the vertical
cylinder about the base's axis that holds the base link's collision geometry (none without any).
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, SceneGraph, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint
from pydrake.solvers import Solve

from ..robot import PLAN_ACCELERATION, Gripper, RobotDescription

DEFAULT_ACCELERATION = PLAN_ACCELERATION  # rad/s^2: what plans are timed at (the file gives no acceleration limit)
IK_TOLERANCE = 1e-6  # m and rad: how close a solution's TCP must come to the pose
VERIFY_TOLERANCE = 1e-5  # each entry of the solution's TCP pose within this of the pose (the solver's own success
# flag let a 1 mm miss through)
DISTINCT = 1e-4  # rad: solutions closer than this are one


class _Chain:
    """The URDF's plant with the arm's joints between `base_link` and `tcp_frame`: FK and seeded IK on it."""

    def __init__(self, path: Path, base_link: str, tcp_frame: str, ik_starts: int) -> None:
        self.plant = MultibodyPlant(0.0)
        self.scene_graph = SceneGraph()  # the collision geometry, for the base's keep-out (parsed once, with the rest)
        self.plant.RegisterAsSourceForSceneGraph(self.scene_graph)
        Parser(self.plant).AddModels(str(path))
        self.plant.WeldFrames(self.plant.world_frame(), self.plant.GetFrameByName(base_link))
        self.plant.Finalize()
        self.tcp = self.plant.GetFrameByName(tcp_frame)
        self.base = self.plant.GetFrameByName(base_link)
        self.joints = self.plant.GetJointIndices()
        arm = []
        body = self.tcp.body()
        while body.index() != self.base.body().index():
            joint = next(self.plant.get_joint(j) for j in self.joints if self.plant.get_joint(j).child_body().index()
                         == body.index())
            if joint.num_positions() == 1:
                arm.append(joint)
            body = joint.parent_body()
        self.arm = arm[::-1]
        self.index = np.array([j.position_start() for j in self.arm])
        self.context = self.plant.CreateDefaultContext()
        self.ik_starts = ik_starts

    def reach(self) -> float:
        """How far the TCP can get from the base's vertical axis: the first arm joint's distance from it, then the
        chain's length from joint origin to joint origin and on to the TCP frame (a prismatic joint adds its
        travel)."""
        context = self.plant.CreateDefaultContext()
        points = [self.plant.CalcRelativeTransform(context, self.base, frame).translation()
                  for frame in [j.frame_on_child() for j in self.arm] + [self.tcp]]
        travel = sum(float(np.max(np.abs(np.concatenate([j.position_lower_limits(), j.position_upper_limits()]))))
                     for j in self.arm if isinstance(j, PrismaticJoint))
        chain = sum(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:]))
        return float(np.hypot(*points[0][:2])) + float(chain) + travel

    def base_keepout(self) -> tuple[float, tuple[float, float]]:
        """(radius, (z low, z high)) of the vertical cylinder about the base link's axis that holds its collision
        geometry, in the base link's frame; (0, (0, 0)) when it has none."""
        inspector = self.scene_graph.model_inspector()
        radius, lows, highs = 0.0, [], []
        for geometry in self.plant.GetCollisionGeometriesForBody(self.base.body()):
            r, (lo, hi) = _keepout(inspector.GetShape(geometry),
                                   self.base.GetFixedPoseInBodyFrame().inverse() @ inspector.GetPoseInFrame(geometry))
            radius, lows, highs = max(radius, r), lows + [lo], highs + [hi]
        return (radius, (min(lows), max(highs))) if lows else (0.0, (0.0, 0.0))

    def full(self, q: np.ndarray) -> np.ndarray:
        x = self.plant.GetPositions(self.context).copy()
        x[self.index] = q
        return x

    def forward(self, q: np.ndarray, X_world_base: np.ndarray) -> np.ndarray:
        self.plant.SetPositions(self.context, self.full(np.asarray(q, float)))
        X = self.plant.CalcRelativeTransform(self.context, self.base, self.tcp).GetAsMatrix4()
        return np.asarray(X_world_base) @ X

    def inverse(self, X_world_tcp: np.ndarray, X_world_base: np.ndarray, q_near: np.ndarray | None = None,
                lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> list[np.ndarray]:
        X = RigidTransform(np.linalg.solve(np.asarray(X_world_base, float), np.asarray(X_world_tcp, float)))
        rng = np.random.default_rng(0)  # the same starts for the same pose: same seed, same plan
        starts = ([] if q_near is None else [np.asarray(q_near, float)])
        starts += [rng.uniform(lower, upper) for _ in range(self.ik_starts - len(starts))]
        found = []
        for q0 in starts:
            ik = InverseKinematics(self.plant, with_joint_limits=True)
            ik.AddPositionConstraint(self.tcp, np.zeros(3), self.base, X.translation() - IK_TOLERANCE,
                                     X.translation() + IK_TOLERANCE)
            ik.AddOrientationConstraint(self.tcp, RotationMatrix(), self.base, X.rotation(), IK_TOLERANCE)
            prog = ik.get_mutable_prog()
            prog.SetInitialGuess(ik.q(), self.full(q0))
            result = Solve(prog)
            if not result.is_success():
                continue
            q = result.GetSolution(ik.q())[self.index]
            reached = np.max(np.abs(self.forward(q, np.eye(4)) - X.GetAsMatrix4())) <= VERIFY_TOLERANCE
            if reached and np.all(q >= lower) and np.all(q <= upper) and all(np.max(np.abs(q - s)) > DISTINCT for s in found):
                found.append(q)
        if q_near is not None:
            found.sort(key=lambda s: float(np.linalg.norm(s - q_near)))
        return found


def description_from_urdf(path: str | Path, *, base_link: str, tcp_frame: str, name: str | None = None,
                          finger_joints: tuple[str, ...] = (), finger_bodies: tuple[str, ...] = (),
                          max_opening: float | None = None, finger_force: float = 20.0,
                          home: np.ndarray | None = None, ik_starts: int = 8,
                          reach: tuple[float, float] | None = None,
                          base_keepout: tuple[float, tuple[float, float]] | None = None) -> RobotDescription:
    """The robot description of the arm in the URDF at `path`: the one-degree-of-freedom joints from `base_link`
    to the `tcp_frame` (their position, velocity and effort limits from the file; plans timed at
    DEFAULT_ACCELERATION), and a parallel-jaw gripper on `finger_joints` (each prismatic, at half the opening;
    `max_opening` defaults to twice the first finger's upper limit). `reach` (m, from the base's axis) defaults to
    (0, the chain's length) and `base_keepout` ((radius, (z low, z high)), m, in the base link's frame) to the
    cylinder that holds the base link's collision geometry (the module's docstring)."""
    path = Path(path)
    chain = _Chain(path, base_link, tcp_frame, ik_starts)
    base_radius, base_z = chain.base_keepout() if base_keepout is None else base_keepout
    arm = chain.arm
    lower = np.array([j.position_lower_limits()[0] for j in arm])
    upper = np.array([j.position_upper_limits()[0] for j in arm])
    velocity = np.array([j.velocity_upper_limits()[0] for j in arm])
    effort = _efforts(chain.plant, arm)
    gripper = None
    if finger_joints:
        first = chain.plant.GetJointByName(finger_joints[0])
        opening = 2 * float(first.position_upper_limits()[0]) if max_opening is None else float(max_opening)
        gripper = Gripper(opening, tuple(finger_joints), tuple(finger_bodies), finger_force)
    return RobotDescription(
        name=name or path.stem, joint_names=tuple(j.name() for j in arm), lower=lower, upper=upper,
        max_velocity=np.where(np.isfinite(velocity), velocity, np.pi), max_acceleration=DEFAULT_ACCELERATION,
        max_effort=effort, model_file=path, base_link=base_link, tcp_frame=tcp_frame,
        forward=chain.forward,
        inverse=functools.partial(_inverse, chain, lower, upper),
        gripper=gripper, home=home, ik_solutions=ik_starts,
        reach=(0.0, chain.reach()) if reach is None else reach, base_radius=base_radius, base_z=base_z,
    )


def _inverse(chain: _Chain, lower: np.ndarray, upper: np.ndarray, X_world_tcp, X_world_base, q_near=None):
    return chain.inverse(X_world_tcp, X_world_base, q_near, lower, upper)


def _efforts(plant: MultibodyPlant, arm) -> np.ndarray:
    """Each joint's effort limit: its actuator's (the URDF's `effort`), or infinite without one."""
    limits = {plant.get_joint_actuator(a).joint().index(): plant.get_joint_actuator(a).effort_limit()
              for a in plant.GetJointActuatorIndices()}
    return np.array([limits.get(j.index(), np.inf) for j in arm])


def _keepout(shape, X_BG: RigidTransform) -> tuple[float, tuple[float, float]]:
    """(radius about the base's z axis, (z low, z high)) that hold one collision shape at X_BG in the base frame."""
    centre = X_BG.translation()
    axis = X_BG.rotation().matrix()[:, 2]
    if isinstance(shape, (Mesh, Convex)):
        hull = shape.GetConvexHull()
        points = np.array([X_BG @ hull.vertex(i) for i in range(hull.num_vertices())])
    elif isinstance(shape, Box):
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * [
            shape.width() / 2, shape.depth() / 2, shape.height() / 2]
        points = np.array([X_BG @ c for c in corners])
    else:
        upright = abs(abs(axis[2]) - 1.0) < 1e-9
        if isinstance(shape, (Cylinder, Capsule)) and upright:  # exact: its radius about its axis, its length along z
            r = shape.radius()
            half = shape.length() / 2 + (r if isinstance(shape, Capsule) else 0.0)
        elif isinstance(shape, Cylinder):  # otherwise a sphere about its centre that holds it
            r = half = float(np.hypot(shape.radius(), shape.length() / 2))
        elif isinstance(shape, Capsule):
            r = half = shape.radius() + shape.length() / 2
        elif isinstance(shape, Ellipsoid):
            r = half = max(shape.a(), shape.b(), shape.c())
        elif isinstance(shape, Sphere):
            r = half = shape.radius()
        else:
            raise ValueError(f"no keep-out for the base link's {type(shape).__name__} geometry: give base_keepout")
        return float(np.hypot(centre[0], centre[1]) + r), (float(centre[2] - half), float(centre[2] + half))
    return float(np.max(np.hypot(points[:, 0], points[:, 1]))), (float(points[:, 2].min()), float(points[:, 2].max()))
