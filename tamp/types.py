"""Value objects every domain's problem uses: colours, boxes standing in the scene, the camera.

All are frozen dataclasses. Lengths in metres, angles in radians, colours as RGBA in [0, 1].
Poses of objects resting on the ground or a table are a centre position (x, y, z) and a yaw.
A domain's own problem type (tamp.domains.<name>.types) is built from these.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Mapping

Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]


class Extras(Mapping[str, Any]):
    """A problem's facts beside its fields ("sampled": the file draws its worlds; "format", "import_notes": it
    was converted from another project's format), fixed once the problem is built: read-only, compared as a dict.
    `with_items` gives a copy with more (what tamp.problem.load_problem adds to a converted file's problem)."""

    __slots__ = ("_items",)

    def __init__(self, items: Mapping[str, Any] | None = None) -> None:
        object.__setattr__(self, "_items", MappingProxyType(dict(items or {})))

    def __getitem__(self, key: str) -> Any:
        return self._items[key]

    def __iter__(self):
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("a problem's extras are read-only (Extras.with_items gives a copy with more)")

    def __repr__(self) -> str:
        return f"Extras({dict(self._items)!r})"

    def __reduce__(self):
        return Extras, (dict(self._items),)

    def with_items(self, **more: Any) -> "Extras":
        return Extras({**self._items, **more})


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
