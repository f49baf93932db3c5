"""Value objects every domain's problem uses: colours, boxes standing in the scene, the camera.

All are frozen dataclasses. Lengths in metres, angles in radians, colours as RGBA in [0, 1].
Poses of objects resting on the ground or a table are a centre position (x, y, z) and a yaw.
A domain's own problem type (tamp.domains.<name>.types) is built from these.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class ObstacleSpec:
    """A static box the robot and what it holds must not touch; `position` is its centre."""

    name: str
    size: Vec3
    position: Vec3
    yaw: float = 0.0
    color: RGBA = (0.45, 0.45, 0.45, 1.0)


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole RGB camera looking at `target` from `distance`, aimed by `pitch` and `yaw`."""

    target: Vec3 = (-0.45, 0.0, 0.25)
    distance: float = 0.7
    pitch: float = -0.7853981633974483
    yaw: float = -1.5707963267948966
    fov_y: float = 0.6981317007977318
    width: int = 64
    height: int = 64

    @classmethod
    def from_fields(cls, fields: Mapping[str, Any]) -> "CameraSpec":
        """A camera of its fields as JSON stores them (the target a list), e.g. a model config's."""
        return cls(**{k: tuple(v) if isinstance(v, (list, tuple)) else v for k, v in fields.items()})
