"""The joint-path shortcut as it was before batching (commit fa32264 of tamp/motion/ompl_planner.py, verbatim but
for the cut of one draw, which batching did not change and both take from `tamp.motion.ompl_planner.shortcut_ends`):
the reference that `benchmarks/shortcut.py` times and tests/tamp/motion/test_shortcut_equivalence.py compares
the library's `random_shortcut` with (same rng state, same path and the same edge checks in the same order)."""
from __future__ import annotations

from typing import Callable

import numpy as np

from tamp.motion.ompl_planner import shortcut_ends

EdgeFn = Callable[[np.ndarray, np.ndarray], bool]


def _arc_lengths(w: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])


def random_shortcut(waypoints: np.ndarray, edge: EdgeFn, checks: int, rng: np.random.Generator, *,
                    range_ratio: float = 0.5, min_gain: float = 1e-2, snap: float = 1e-3,
                    stop: Callable[[], bool] | None = None) -> tuple[np.ndarray, int]:
    """Shorten a polyline by joining two random points on it (anywhere on its segments, not only
    at vertices) straight wherever that edge is free; returns (waypoints, edge checks spent).

    At most `checks` edge checks: a pair that would shorten the path by less than `min_gain` rad
    costs none and is not checked. The second point lies within `range_ratio` of the path's length
    from the first. Points within `snap` rad of a vertex become that vertex; `stop()` true ends it
    early (the query's budget is spent). Random only through
    `rng` (same generator state, same result).
    """
    w = np.asarray(waypoints, float).copy()
    spent, draws = 0, 0
    while spent < checks and draws < 20 * checks and len(w) > 2 and not (stop is not None and stop()):
        draws += 1
        s = _arc_lengths(w)
        total = s[-1]
        a = rng.uniform(0.0, total)
        b = min(max(a + rng.uniform(-range_ratio, range_ratio) * total, 0.0), total)
        a, b = min(a, b), max(a, b)
        cut = shortcut_ends(w, s, a, b, snap, min_gain)  # the per-draw evaluation the batching left as it was
        if cut is None:
            continue
        head, pa, tail, pb = cut
        spent += 1
        if edge(pa, pb):  # the very edge checked joins the path
            w = np.vstack([head, pa, pb, tail])
    return w, spent
