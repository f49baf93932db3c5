"""Axis-aligned boxes in joint space as plain state and edge callables (no Drake): the obstacles of the motion
tests."""
import numpy as np


def segment_hits_box(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the segment a-b meets the closed axis-aligned box lo..hi (slab test, exact up to rounding)."""
    d = b - a
    t0, t1 = 0.0, 1.0
    for k in range(len(a)):
        if d[k] == 0.0:
            if not lo[k] <= a[k] <= hi[k]:
                return False
            continue
        u, v = sorted(((lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]))
        t0, t1 = max(t0, u), min(t1, v)
        if t0 > t1:
            return False
    return True


def box_callables(boxes):
    """(state_free, edge_free) for configurations and straight segments that must miss every (lo, hi) box."""
    def state_free(q: np.ndarray) -> bool:
        return not any(np.all(q >= lo) and np.all(q <= hi) for lo, hi in boxes)

    def edge_free(a: np.ndarray, b: np.ndarray) -> bool:
        return not any(segment_hits_box(a, b, lo, hi) for lo, hi in boxes)
    return state_free, edge_free
