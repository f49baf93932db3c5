"""Footprints of blocks and obstacles on the table, and whether two of them overlap (separating axes)."""
from __future__ import annotations

import math

import numpy as np

from .types import BlockSpec, ObstacleSpec

TOUCH_TOL = 1e-9  # footprints closer than this to touching count as touching, not overlapping


def footprint(spec: BlockSpec | ObstacleSpec) -> np.ndarray:
    """The four (x, y) corners of an object's footprint, as a 4x2 array."""
    sx, sy = (spec.size, spec.size) if isinstance(spec, BlockSpec) else spec.size[:2]
    c, s = math.cos(spec.yaw), math.sin(spec.yaw)
    local = np.array([[sx, sy], [-sx, sy], [-sx, -sy], [sx, -sy]]) / 2
    return local @ np.array([[c, s], [-s, c]]) + np.array(spec.position[:2])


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
