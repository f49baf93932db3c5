"""Shortcut speed: the library's batched `random_shortcut` against the per-draw reference it replaced, same inputs.

    python benchmarks/shortcut.py --queries 100 --seed 0 --repeats 5

The inputs: the UR5 queries of benchmarks/paths.py (stack_obstacle scenes sampled per seed, elbow-up start and
goal configurations whose straight joint line collides, half of them carrying a block). Query i's input is the
certified path MotionPlanner plans with seed `seed + i` before its shortcut (`shortcut_checks=0`), the planner's
padded shortcut edge check (`MotionPlanner.shortcut_edge`), SHORTCUT_CHECKS checks and `default_rng(seed + i)`.
`live` runs both implementations on every input in alternating order, Drake edge checks included, and compares
their waypoints, check counts, edge and stop calls and generator states after; `replay` runs every input again
`--repeats` times per implementation, interleaved, its edges answered from the live record (no Drake): the draw
loop's own cost. Medians of ms per call; the exit status is 1 if any output differed.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from motion import make_queries  # benchmarks/motion.py (this script's folder is on sys.path)
from shortcut_reference import random_shortcut as reference_shortcut  # the per-draw code, verbatim

from tamp.arm import MotionPlanner
from tamp.motion import MotionError, path_length
from tamp.motion.ompl_planner import SHORTCUT_CHECKS, random_shortcut

IMPLEMENTATIONS = {"reference": reference_shortcut, "batched": random_shortcut}


def make_inputs(queries, seed: int) -> list[dict]:
    """Each query's shortcut input as the planner would give it: (certified path, padded edge, seed); the queries
    planned without a search (a straight line) or not at all are left out."""
    inputs = []
    for i, (world, state, q0, q1, _) in enumerate(queries):
        planner = MotionPlanner(world, seed=seed + i, shortcut_checks=0)
        try:
            path = planner.plan(q0, q1, state)
        except MotionError:
            continue
        if len(path.waypoints) > 2:
            inputs.append(dict(waypoints=np.array(path.waypoints), edge=planner.shortcut_edge(state), seed=seed + i))
    return inputs


def run(impl, waypoints: np.ndarray, edge, seed: int) -> dict:
    """One call of `impl` as the planner makes it (stop asked before each draw: the planner's budget, never spent
    here), its edge calls and their answers logged: output, log, generator state after, seconds."""
    log = []

    def logged(a, b):
        ok = bool(edge(a, b))
        log.append((a.tobytes(), b.tobytes(), ok))
        return ok

    rng = np.random.default_rng(seed)
    t = time.perf_counter()
    out, spent = impl(waypoints, logged, SHORTCUT_CHECKS, rng, stop=lambda: False)
    return dict(t=time.perf_counter() - t, out=out, spent=spent, log=log, state=rng.bit_generator.state)


def same(a: dict, b: dict) -> bool:
    """Two calls on one input gave the same waypoints, check count, edge calls and generator state."""
    return (np.array_equal(a["out"], b["out"]) and a["spent"] == b["spent"] and a["log"] == b["log"]
            and a["state"] == b["state"])


def answered(log: list):
    """An edge callable answering a recorded call sequence in order (asserting each call is the recorded one)."""
    calls = iter(log)

    def edge(a, b):
        ka, kb, ok = next(calls)
        assert a.tobytes() == ka and b.tobytes() == kb
        return ok
    return edge


def report(label: str, seconds: dict, matched: bool) -> None:
    """One line: each implementation's median ms per call, their ratio and whether the outputs matched."""
    ms = {m: float(np.median(t)) * 1e3 for m, t in seconds.items()}
    print(f"== {label}: reference {ms['reference']:.2f} ms, batched {ms['batched']:.2f} ms per call (median), "
          f"reference / batched {ms['reference'] / ms['batched']:.2f}x; outputs matched: {matched}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-scene", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=5, help="replays of each input per implementation")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    queries = make_queries(args.queries, args.seed, args.per_scene, blocked=True, goal_config=True)
    inputs = make_inputs(queries, args.seed)
    print(f"#### {len(inputs)} shortcut inputs from {len(queries)} UR5 queries whose straight joint line collides "
          f"(seed {args.seed}; made in {time.perf_counter() - t0:.1f} s): certified paths of median "
          f"{np.median([len(x['waypoints']) for x in inputs]):.0f} waypoints, "
          f"{np.median([path_length(x['waypoints']) for x in inputs]):.2f} rad; {SHORTCUT_CHECKS} checks each")
    names = list(IMPLEMENTATIONS)
    live = []
    for k, x in enumerate(inputs):
        order = names if k % 2 == 0 else names[::-1]
        live.append({m: run(IMPLEMENTATIONS[m], x["waypoints"], x["edge"], x["seed"]) for m in order})
    live_ok = all(same(r["reference"], r["batched"]) for r in live)
    report("live (the padded Drake edge checks included)", {m: [r[m]["t"] for r in live] for m in names}, live_ok)
    print(f"  checks spent: median {np.median([r['batched']['spent'] for r in live]):.0f}; path length "
          f"{np.median([path_length(x['waypoints']) for x in inputs]):.2f} -> "
          f"{np.median([path_length(r['batched']['out']) for r in live]):.2f} rad (median)")

    times = {m: [[] for _ in inputs] for m in names}
    replay_ok = True
    for rep in range(args.repeats):
        for k, (x, r) in enumerate(zip(inputs, live)):
            for m in (names if (rep + k) % 2 == 0 else names[::-1]):
                got = run(IMPLEMENTATIONS[m], x["waypoints"], answered(r["reference"]["log"]), x["seed"])
                times[m][k].append(got["t"])
                replay_ok &= same(got, r["reference"])
    report(f"replay (edges answered from the record, {args.repeats} runs each)",
           {m: [np.median(t) for t in times[m]] for m in names}, replay_ok)
    print(f"== every output matched: {live_ok and replay_ok}")
    return 0 if live_ok and replay_ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
