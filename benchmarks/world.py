"""World-model figures: collision check, IK, render and build times on sampled stack_obstacle scenes.

Run: python benchmarks/world.py [--problem problems/stack_obstacle.yaml] [--seeds 5] [--n 2000]
Prints medians (and p95) in microseconds/milliseconds next to the targets of issue 2.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from tamp import load_problem, make_world
from tamp.domains.stack.samplers import top_down


def timed(fn, n):
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return np.array(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="problems/stack_obstacle.yaml")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--n", type=int, default=2000)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    build, check, check_raw, check_ws, ik, render, free = [], [], [], [], [], [], []
    for seed in range(args.seeds):
        problem = load_problem(args.problem, seed=seed)
        t = time.perf_counter()
        world = make_world(problem)
        build.append(time.perf_counter() - t)
        state = world.initial_state()
        qs = rng.uniform(-np.pi, np.pi, size=(args.n, 6))
        it = iter(qs)
        check.append(timed(lambda: world.collision_free(next(it), state), args.n))
        free.append(np.mean([world.collision_free(q, state) for q in qs[:200]]))
        xs = [world.positions(q, state) for q in qs]
        it2 = iter(xs)
        check_raw.append(timed(lambda: world.checker.CheckConfigCollisionFree(next(it2)), args.n))
        # Configurations the planner actually asks about: top-down tool poses over the table.
        ws = []
        while len(ws) < args.n // 4:
            X = top_down([rng.uniform(-0.65, -0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.03, 0.3)],
                         rng.uniform(-np.pi, np.pi))
            sols = world.ik(X, q_near=state.q)
            if sols:
                ws.append(min(sols, key=lambda v: np.linalg.norm(v - state.q)))
        it4 = iter(ws)
        check_ws.append(timed(lambda: world.collision_free(next(it4), state), len(ws)))
        poses = [world.fk(q) for q in qs]
        it3 = iter(poses)
        ik.append(timed(lambda: world.ik(next(it3)), args.n))
        world.render(state)  # warm-up
        render.append(timed(lambda: world.render(state.with_q(rng.uniform(-1, 1, 6))), 200))
    cat = np.concatenate
    rows = [
        ("config check, uniform random q", cat(check) * 1e6, "us", 100),
        ("config check, workspace q (IK of tool poses)", cat(check_ws) * 1e6, "us", 100),
        ("  of which Drake CheckConfigCollisionFree", cat(check_raw) * 1e6, "us", None),
        ("IK, all solutions (World.ik)", cat(ik) * 1e6, "us", 100),
        ("64x64 render after warm-up", cat(render) * 1e3, "ms", 5),
        ("build World from Problem", np.array(build), "s", 1),
    ]
    print(f"problem {args.problem}, {args.seeds} seeds, {args.n} random configurations each "
          f"({np.mean(free):.0%} collision-free)")
    print(f"{'figure':48s} {'median':>9s} {'p95':>9s}  unit  target  met")
    for name, v, unit, target in rows:
        med = float(np.median(v))
        met = "" if target is None else ("yes" if med <= target else "NO")
        tgt = "" if target is None else f"<= {target}"
        print(f"{name:48s} {med:9.2f} {np.percentile(v, 95):9.2f}  {unit:4s}  {tgt:6s}  {met}")


if __name__ == "__main__":
    main()
