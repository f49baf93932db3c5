"""The stacking problem's value objects: blocks (cubes or boxes), the table and named surfaces, the goal,
and the Problem itself.

All are frozen dataclasses. Lengths in metres, angles in radians, colours as RGBA in [0, 1].
Poses of objects resting on the table are given by a centre position (x, y, z) and a yaw.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ...types import RGBA, CameraSpec, Extras, ObstacleSpec, Vec3

__all__ = ["BlockSpec", "CameraSpec", "GoalSpec", "ObstacleSpec", "PoseGoal", "Problem", "SurfaceSpec", "TableSpec"]

GRIPPER_OPEN = 0.085  # m: a fully open command (the UR5 gripper's stroke); a gripper opens to at most its own
# (the Panda hand's 8 cm: samplers.open_width), and the learned models encode this opening as 1
AT_POSE_TOL_M = 0.01  # m: an `at_pose` goal holds when the object's centre is this close to the pose
AT_POSE_TOL_YAW = 0.1  # rad: and its yaw this close (modulo the box's symmetry: a quarter turn for a square top)


@dataclass(frozen=True)
class BlockSpec:
    """A movable block: a cube (`size` its edge) or an upright box (`size` = (x, y, z)); `position` is its
    centre in the world frame."""

    name: str
    color: RGBA
    size: float | Vec3
    position: Vec3
    yaw: float = 0.0

    @property
    def dims(self) -> Vec3:
        """The box's extents (x, y, z); a cube's three edges."""
        return (self.size,) * 3 if isinstance(self.size, (int, float)) else tuple(self.size)

    @property
    def is_cube(self) -> bool:
        return isinstance(self.size, (int, float))

    @property
    def height(self) -> float:
        return self.dims[2]


@dataclass(frozen=True)
class TableSpec:
    """The table; its top surface is the plane z = `top_z`, centred at `center_xy`."""

    size: Vec3 = (1.2, 1.2, 0.05)
    center_xy: tuple[float, float] = (-0.3, 0.0)
    top_z: float = 0.0
    color: RGBA = (0.76, 0.65, 0.50, 1.0)


@dataclass(frozen=True)
class SurfaceSpec:
    """A named support surface (a table): a box of `size` (x, y, thickness) whose top, at `top_z`, is
    centred at `center_xy` and turned by `yaw`."""

    name: str
    size: Vec3 = (0.4, 0.75, 0.05)
    center_xy: tuple[float, float] = (0.6, 0.0)
    top_z: float = 0.0
    yaw: float = 0.0
    color: RGBA = (0.76, 0.65, 0.50, 1.0)

    def local_xy(self, xy) -> tuple[float, float]:
        """A world point (x, y) in the surface's own frame (its top's centre, turned by its yaw)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = xy[0] - self.center_xy[0], xy[1] - self.center_xy[1]
        return c * dx + s * dy, -s * dx + c * dy

    def holds_xy(self, xy, margin: float = 0.0) -> bool:
        """Whether the point lies on the top, at least `margin` inside its edges."""
        u, v = self.local_xy(xy)
        return abs(u) <= self.size[0] / 2 - margin + 1e-9 and abs(v) <= self.size[1] / 2 - margin + 1e-9


@dataclass(frozen=True)
class PoseGoal:
    """An `at_pose` goal: `object`'s centre back at `position` with `yaw` (AT_POSE_TOL_M, AT_POSE_TOL_YAW)."""

    object: str
    position: Vec3
    yaw: float = 0.0


@dataclass(frozen=True)
class GoalSpec:
    """What counts as solved: every (top, bottom) pair in `on` holds (a bottom may be a surface's name),
    every `at_pose` object is at its pose, and, when `any_stack` is set, some tower of at least that many
    blocks stands."""

    on: tuple[tuple[str, str], ...] = ()
    any_stack: int | None = None
    at_pose: tuple[PoseGoal, ...] = ()


@dataclass(frozen=True)
class Problem:
    """A concrete scene (sampled from a distribution when the file gives one) and its goal."""

    name: str
    source: str
    seed: int
    blocks: tuple[BlockSpec, ...]
    obstacles: tuple[ObstacleSpec, ...]
    table: TableSpec
    camera: CameraSpec
    goal: GoalSpec
    start_q: tuple[float, ...]
    start_gripper: float = GRIPPER_OPEN
    episode_time_limit_s: float = 30.0  # s of executed motion the plan may take
    domain: str = "stack"
    # every block name a world of the problem's file may have, in palette order, when the file draws
    # its blocks' colours (its label vocabulary and dataset objects); empty: just this world's blocks
    block_pool: tuple[str, ...] = ()
    # named support surfaces (a file with `surfaces`; its `table`, if given, is the one named "table");
    # empty: the one `table` (every file from before surfaces)
    surfaces: tuple[SurfaceSpec, ...] = ()
    robot: str = "ur5"  # the arm, by its name in tamp.robot.ARMS ("ur5", "panda")
    robot_base: tuple = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))  # X_WB
    extras: Extras = field(default_factory=Extras, compare=False, hash=False)  # read-only (tamp.types.Extras)

    def block(self, name: str) -> BlockSpec:
        """The block called `name` (KeyError if there is none)."""
        for b in self.blocks:
            if b.name == name:
                return b
        raise KeyError(name)

    @property
    def block_names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.blocks)

    @property
    def supports(self) -> tuple[SurfaceSpec, ...]:
        """Every support surface: `surfaces`, or the table as the surface named "table"."""
        if self.surfaces:
            return self.surfaces
        t = self.table
        return (SurfaceSpec("table", t.size, t.center_xy, t.top_z, 0.0, t.color),)

    def surface(self, name: str) -> SurfaceSpec:
        """The support surface called `name` (KeyError if there is none)."""
        for s in self.supports:
            if s.name == name:
                return s
        raise KeyError(name)

    def pose_surface(self, goal: PoseGoal) -> str | None:
        """The surface an `at_pose` goal's pose rests on (its top under the centre, half the height below it)."""
        h = self.block(goal.object).height
        for s in self.supports:
            if s.holds_xy(goal.position[:2]) and abs(goal.position[2] - h / 2 - s.top_z) < 0.01:
                return s.name
        return None

    @property
    def surface_names(self) -> tuple[str, ...]:
        """The surfaces the symbolic model names (place-on-surface options, `on` facts): every support
        when surfaces are in play (a file with `surfaces`, a start stack, a goal on a surface or at a pose),
        else none, so the problems from before surfaces keep their options."""
        return tuple(s.name for s in self.supports) if self.extras.get("surfaces_in_play", False) else ()

    @property
    def possible_blocks(self) -> tuple[str, ...]:
        """Every block name a world of this problem's file may have (`block_pool`, or this world's)."""
        return self.block_pool or self.block_names
