"""The batched `random_shortcut` is the per-draw one it replaced (benchmarks/shortcut_reference.py, verbatim):
for the same generator state the same waypoints and check count, the same edge and stop calls in the same
order, and the generator left in the same state, on seeded random 6- and 7-joint paths and edge callables."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from tamp.motion.ompl_planner import random_shortcut

from .boxes import segment_hits_box

ROOT = Path(__file__).resolve().parents[3]
spec = importlib.util.spec_from_file_location("shortcut_reference", ROOT / "benchmarks" / "shortcut_reference.py")
reference = importlib.util.module_from_spec(spec)
spec.loader.exec_module(reference)

CASES = 300


def random_path(rng: np.random.Generator, dim: int) -> np.ndarray:
    """A polyline of 2-24 waypoints: a random walk, a nearly straight line, or one with repeated and nearby
    waypoints (zero-length segments, vertices within the snap distance)."""
    n = int(rng.integers(2, 25))
    kind = rng.integers(3)
    if kind == 0:
        return np.cumsum(rng.normal(scale=rng.uniform(0.05, 0.8), size=(n, dim)), axis=0)
    if kind == 1:
        t = np.sort(rng.uniform(0, 1, n))
        return rng.normal(size=dim) + t[:, None] * rng.normal(size=dim) + rng.normal(scale=1e-3, size=(n, dim))
    w = np.cumsum(rng.normal(scale=0.3, size=(n, dim)), axis=0)
    for i in rng.integers(0, n - 1, size=n // 3):
        w[i + 1] = w[i] + (0.0 if rng.random() < 0.5 else rng.normal(scale=4e-4, size=dim))
    return w


class Recorder:
    """Edge and stop callables that log every call: edges fail through random boxes around the path (or, in one
    case of three, on coin flips of their own generator); stop turns true after a random number of calls."""

    def __init__(self, rng: np.random.Generator, w: np.ndarray, seed: int) -> None:
        span_lo, span_hi = w.min(axis=0), w.max(axis=0)
        centres = span_lo + rng.uniform(size=(int(rng.integers(1, 6)), w.shape[1])) * (span_hi - span_lo)
        half = rng.uniform(0.05, 0.6, size=centres.shape) * (span_hi - span_lo + 0.1)
        self.boxes = list(zip(centres - half, centres + half))
        self.coin = np.random.default_rng(seed) if rng.random() < 1 / 3 else None
        self.stop_after = int(rng.integers(0, 400)) if rng.random() < 0.3 else None
        self.log: list = []
        self.stops = 0

    def edge(self, a: np.ndarray, b: np.ndarray) -> bool:
        self.log.append(("edge", a.tobytes(), b.tobytes()))
        if self.coin is not None:
            return bool(self.coin.random() < 0.5)
        return not any(segment_hits_box(a, b, lo, hi) for lo, hi in self.boxes)

    def stop(self) -> bool:
        self.log.append(("stop",))
        self.stops += 1
        return self.stop_after is not None and self.stops > self.stop_after


def case(seed: int):
    """A case's inputs from its seed: path, checks, options, the shortcut generator's state, the Recorder's seed."""
    rng = np.random.default_rng(seed)
    dim = 6 if seed % 2 == 0 else 7
    w = random_path(rng, dim)
    checks = int(rng.choice([0, 1, 3, 10, 40, 40, 100]))
    options = {}
    if rng.random() < 0.3:
        options["range_ratio"] = float(rng.uniform(0.05, 1.0))
    if rng.random() < 0.3:
        options["min_gain"] = float(rng.choice([0.0, 1e-4, 1e-2, 0.1, 0.5]))
    if rng.random() < 0.3:
        options["snap"] = float(rng.choice([0.0, 1e-3, 0.05, 0.3]))
    state = np.random.default_rng(seed + 10**6).bit_generator.state
    return w, checks, options, state, rng.integers(2**31)


def run(fn, seed: int):
    """One implementation on a case: (waypoints, spent, call log, the generator's state after, the input path)."""
    w, checks, options, state, sub = case(seed)
    rec = Recorder(np.random.default_rng(sub), w, int(sub))
    gen = np.random.default_rng()
    gen.bit_generator.state = state
    stop = rec.stop if rec.stop_after is not None or seed % 3 == 0 else None
    out, spent = fn(w.copy(), rec.edge, checks, gen, stop=stop, **options)
    return out, spent, rec.log, gen.bit_generator.state, w


@pytest.mark.parametrize("block", range(4))
def test_same_path_same_calls_same_generator_state(block):
    seeds = range(block * CASES // 4, (block + 1) * CASES // 4)
    shortened = stopped = 0
    for seed in seeds:
        new_w, new_n, new_log, new_state, w = run(random_shortcut, seed)
        old_w, old_n, old_log, old_state, _ = run(reference.random_shortcut, seed)
        assert np.array_equal(new_w, old_w) and new_w.shape == old_w.shape, seed
        assert new_n == old_n, seed
        assert new_log == old_log, seed
        assert new_state == old_state, seed
        shortened += len(new_w) != len(w) or not np.array_equal(new_w, w)
        stopped += any(e[0] == "stop" for e in new_log)
    # the cases exercise what they are for: many paths shortened, many runs asking stop()
    assert shortened > len(seeds) // 4 and stopped > len(seeds) // 4
