"""Footprints of blocks and obstacles on the table, and whether two of them overlap: in the plane
(separating axes), and in space (footprints and height ranges both)."""
from __future__ import annotations

import math

import numpy as np

from .types import BlockSpec, ObstacleSpec

TOUCH_TOL = 1e-9  # footprints closer than this to touching count as touching, not overlapping


def footprint(spec: BlockSpec | ObstacleSpec) -> np.ndarray:
    """The four (x, y) corners of an object's footprint, as a 4x2 array."""
    return box_corners(spec.position[:2], spec.yaw, spec.dims[:2] if isinstance(spec, BlockSpec) else spec.size[:2])


def box_corners(xy, yaw: float, dims) -> np.ndarray:
    """The four (x, y) corners, as a 4x2 array, of a box footprint of (x, y) size `dims` centred at `xy` and
    turned by `yaw` about world z."""
    c, s = math.cos(yaw), math.sin(yaw)
    return _corners(xy, np.array([[c, s], [-s, c]]), dims)


def pose_corners(X: np.ndarray, size) -> np.ndarray:
    """The four (x, y) corners, as a 4x2 array, of the footprint of a box at the 4x4 pose X (its x and y axes
    as X's rotation has them, projected on the table): `size` a cube's edge or a box's dims."""
    return _corners(X[:2, 3], X[:2, :2].T, np.broadcast_to(np.asarray(size, float), (3,))[:2])


def _corners(xy, rows: np.ndarray, dims) -> np.ndarray:
    """The corners (+x +y first, counter-clockwise) of a `dims` box centred at `xy`, its local corners turned by
    the 2x2 `rows` (a row vector's rotation: the box's axes as rows)."""
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * np.asarray(dims, float) / 2
    return local @ rows + np.asarray(xy, float)


def footprints_overlap(a: np.ndarray, b: np.ndarray, tol: float = TOUCH_TOL) -> bool:
    """Whether two convex footprints (corner arrays) overlap, by the separating-axis test.

    Footprints that only touch (within `tol`) do not overlap.
    """
    for corners in (a, b):
        edges = np.roll(corners, -1, axis=0) - corners
        for edge in edges:
            axis = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            pa, pb = a @ axis, b @ axis
            if pa.max() <= pb.min() + tol or pb.max() <= pa.min() + tol:
                return False
    return True


def footprint_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The distance in the plane between two convex footprints (corner arrays); 0 when they overlap."""
    if footprints_overlap(a, b, tol=0.0):
        return 0.0
    gaps = []
    for points, corners in ((a, b), (b, a)):
        starts, edges = corners, np.roll(corners, -1, axis=0) - corners
        for p in points:
            t = np.clip(np.einsum("ij,ij->i", p - starts, edges) / np.einsum("ij,ij->i", edges, edges), 0.0, 1.0)
            gaps.append(np.linalg.norm(starts + t[:, None] * edges - p, axis=1).min())
    return float(min(gaps))


def z_extent(spec: BlockSpec | ObstacleSpec) -> tuple[float, float]:
    """The lowest and highest z of an object (its box is upright: only yaw turns it)."""
    height = spec.height if isinstance(spec, BlockSpec) else spec.size[2]
    return spec.position[2] - height / 2, spec.position[2] + height / 2


def extents_overlap(a: tuple[float, float], b: tuple[float, float], tol: float = TOUCH_TOL) -> bool:
    """Whether two intervals share more than a point (intervals that only touch do not overlap)."""
    return a[0] < b[1] - tol and b[0] < a[1] - tol


def boxes_overlap(a: BlockSpec | ObstacleSpec, b: BlockSpec | ObstacleSpec,
                  corners_a: np.ndarray | None = None, corners_b: np.ndarray | None = None) -> bool:
    """Whether two objects interpenetrate in space; objects that only touch (side by side, or one
    resting on the other) do not. Precomputed footprints may be passed."""
    if not extents_overlap(z_extent(a), z_extent(b)):
        return False
    return footprints_overlap(footprint(a) if corners_a is None else corners_a,
                              footprint(b) if corners_b is None else corners_b)


def footprint_distance(spec: BlockSpec | ObstacleSpec, xy: tuple[float, float] = (0.0, 0.0)) -> float:
    """The distance in the plane from the point `xy` to an object's footprint (0 when inside it)."""
    sx, sy = spec.dims[:2] if isinstance(spec, BlockSpec) else spec.size[:2]
    c, s = math.cos(spec.yaw), math.sin(spec.yaw)
    dx, dy = xy[0] - spec.position[0], xy[1] - spec.position[1]
    local = np.array([c * dx + s * dy, -s * dx + c * dy])  # the point in the object's frame
    return float(np.linalg.norm(np.maximum(np.abs(local) - np.array([sx, sy]) / 2, 0.0)))
