"""`Trajectory`: a timed joint-space motion, rest to rest (what a plan step carries, for any robot)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Configurations `q` (M, n) and velocities `qd` at times `t` (M,), from rest to rest."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    deviation: float = 0.0  # rad: largest distance of a sample from the input polyline
    method: str = "spline"
    certified_in: Any = None  # the scene (a WorldState) in which its samples were certified collision-free, or None

    @property
    def duration(self) -> float:
        return float(self.t[-1])
