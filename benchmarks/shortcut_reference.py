"""The joint-path shortcut as it was before batching (commit fa32264 of tamp/motion/ompl_planner.py, verbatim):
the reference that `benchmarks/shortcut.py` times and tests/tamp/motion/test_shortcut_equivalence.py compares
the library's `random_shortcut` with (same rng state, same path and the same edge checks in the same order)."""
from __future__ import annotations

from typing import Callable

import numpy as np

EdgeFn = Callable[[np.ndarray, np.ndarray], bool]


def _arc_lengths(w: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])


def _point_at(w: np.ndarray, s: np.ndarray, x: float) -> tuple[int, np.ndarray]:
    """Segment index i and the point at arc length x of the polyline w (s: its arc lengths)."""
    i = int(min(max(np.searchsorted(s, x, side="right") - 1, 0), len(w) - 2))
    seg = s[i + 1] - s[i]
    lam = 0.0 if seg <= 0 else min(max((x - s[i]) / seg, 0.0), 1.0)
    return i, w[i] + lam * (w[i + 1] - w[i])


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
        ia, pa = _point_at(w, s, a)
        ib, pb = _point_at(w, s, b)
        if ia == ib:
            continue
        head, sa = w[:ia + 1], a  # the path kept before pa (pa snapped to a vertex is that vertex)
        if np.linalg.norm(pa - w[ia]) <= snap:
            head, pa, sa = w[:ia], w[ia], s[ia]
        elif np.linalg.norm(pa - w[ia + 1]) <= snap:
            pa, sa = w[ia + 1], s[ia + 1]
        tail, sb = w[ib + 1:], b  # the path kept after pb
        if np.linalg.norm(pb - w[ib + 1]) <= snap:
            tail, pb, sb = w[ib + 2:], w[ib + 1], s[ib + 1]
        elif np.linalg.norm(pb - w[ib]) <= snap:
            pb, sb = w[ib], s[ib]
        if sb - sa - float(np.linalg.norm(pb - pa)) < min_gain:
            continue
        spent += 1
        if edge(pa, pb):  # the very edge checked joins the path
            w = np.vstack([head, pa, pb, tail])
    return w, spent
