"""The stacking problem's value objects: blocks, the table, the goal, and the Problem itself.

All are frozen dataclasses. Lengths in metres, angles in radians, colours as RGBA in [0, 1].
Poses of objects resting on the table are given by a centre position (x, y, z) and a yaw.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ...arm.ur5 import GRIPPER_MAX
from ...types import RGBA, CameraSpec, ObstacleSpec, Vec3

__all__ = ["BlockSpec", "CameraSpec", "GoalSpec", "ObstacleSpec", "Problem", "TableSpec"]


@dataclass(frozen=True)
class BlockSpec:
    """A cube to be stacked; `position` is its centre in the world frame."""

    name: str
    color: RGBA
    size: float
    position: Vec3
    yaw: float = 0.0


@dataclass(frozen=True)
class TableSpec:
    """The table; its top surface is the plane z = `top_z`, centred at `center_xy`."""

    size: Vec3 = (1.2, 1.2, 0.05)
    center_xy: tuple[float, float] = (-0.3, 0.0)
    top_z: float = 0.0
    color: RGBA = (0.76, 0.65, 0.50, 1.0)


@dataclass(frozen=True)
class GoalSpec:
    """What counts as solved: every (top, bottom) pair in `on` holds, and, when
    `any_stack` is set, some tower of at least that many blocks stands."""

    on: tuple[tuple[str, str], ...] = ()
    any_stack: int | None = None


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
    start_gripper: float = GRIPPER_MAX
    episode_time_limit_s: float = 30.0  # s of executed motion the plan may take
    domain: str = "stack"
    # every block name a world of the problem's file may have, in palette order, when the file draws
    # its blocks' colours (its label vocabulary and dataset objects); empty: just this world's blocks
    block_pool: tuple[str, ...] = ()
    extras: dict = field(default_factory=dict, compare=False, hash=False)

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
    def possible_blocks(self) -> tuple[str, ...]:
        """Every block name a world of this problem's file may have (`block_pool`, or this world's)."""
        return self.block_pool or self.block_names
