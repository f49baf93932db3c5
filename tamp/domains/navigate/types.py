"""Value objects of a navigation problem (frozen dataclasses; metres, radians, RGBA in [0, 1])."""
from __future__ import annotations

from dataclasses import dataclass, field

from ...types import RGBA, CameraSpec, Extras, ObstacleSpec

SHAPES = ("cylinder", "box", "cone")


@dataclass(frozen=True)
class NavObject:
    """An object the robot may investigate: a static primitive standing on the ground at (x, y), turned by yaw.

    `size` is (sx, sy, height); for a cylinder or cone sx = sy = its diameter."""

    name: str
    shape: str
    size: tuple[float, float, float]
    color: RGBA
    position: tuple[float, float]
    yaw: float = 0.0

    @property
    def radius(self) -> float:
        """The radius of the object's footprint's bounding circle (standoffs are measured from it)."""
        if self.shape == "box":
            return 0.5 * (self.size[0] ** 2 + self.size[1] ** 2) ** 0.5
        return 0.5 * self.size[0]


@dataclass(frozen=True)
class RobotSpec:
    """The Husky-sized base: footprint length (along its heading) x width x height, and wheel radius."""

    size: tuple[float, float, float] = (0.99, 0.67, 0.39)
    wheel_radius: float = 0.165
    turning_radius: float = 0.5  # m: of the Reeds-Shepp curves it drives along

    @property
    def half_length(self) -> float:
        return 0.5 * self.size[0]

    @property
    def radius(self) -> float:
        """Bounding-circle radius of the footprint."""
        return 0.5 * (self.size[0] ** 2 + self.size[1] ** 2) ** 0.5


@dataclass(frozen=True)
class StandoffSpec:
    """Where investigating an object ends: the base's centre `gap` beyond the robot's front half-length
    and the object's bounding circle, facing the object's centre, within the tolerances."""

    gap: float = 0.4
    distance_tol: float = 0.2
    facing_tol: float = 0.2  # rad


@dataclass(frozen=True)
class NavGoal:
    """Solved when the robot stands at a standoff pose of `investigate`."""

    investigate: str


@dataclass(frozen=True)
class NavProblem:
    """A concrete yard (sampled from the file's distribution with `seed`) and its goal."""

    name: str
    source: str
    seed: int
    yard: tuple[float, float]  # size x, y, centred at the origin
    ground_color: RGBA
    camera: CameraSpec
    robot: RobotSpec
    objects: tuple[NavObject, ...]
    clutter: tuple[ObstacleSpec, ...]
    start_pose: tuple[float, float, float]  # x, y, yaw
    standoff: StandoffSpec
    goal: NavGoal
    episode_time_limit_s: float = 30.0  # s of executed driving the plan may take
    domain: str = "navigate"
    extras: Extras = field(default_factory=Extras, compare=False, hash=False)  # read-only (tamp.types.Extras)

    def object(self, name: str) -> NavObject:
        """The object called `name` (KeyError if there is none)."""
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(name)

    @property
    def object_names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    block_names = object_names  # the name datasets and the shared code use for "the objects whose poses count"
