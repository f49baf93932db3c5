"""The cost of checking a found plan before it is returned: the timed trajectory's certification and the
execution rules, each against the edge-by-edge way, in the same run.

Run: python benchmarks/execution_check.py PROBLEM.yaml [PROBLEM.yaml ...] [--seeds 0] [--search pddl]
     [--repeats 3]
Each problem (ours or a drake-tamp file) is planned with the geometric sampler (90 s). On its plan, the checks the
search runs on every plan it returns are timed (`--repeats` times each, the two ways alternating):
- certification of each timed step's samples in its start state (`refine.timed`'s check): `certify_path`, which
  starts each edge from the clearance its predecessor ended on, against `certify_edge` on each edge alone;
- the execution rules (`execute.execute`): a step certified in the scene it runs in is not checked for contact
  again, and elsewhere `World.step_collision_free` checks a segment whose start was checked; against Drake's edge
  check (`World.edge_collision_free`, both ends) on every segment of every step.
Printed per plan: the median seconds of each way, their ratio, and whether the verdicts agree (they must).
"""
from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

import numpy as np
from solve import geometric_plan  # benchmarks/solve.py (this script's folder is on sys.path)

from tamp.cli import run_main
from tamp.plan import Plan


def _seconds(fn) -> tuple[float, object]:
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def measure(path: str, seed: int, search: str, repeats: int) -> dict | None:
    """{'certify': (edge-by-edge s, path s, agree), 'execute': (...)} for one plan; None when none is found."""
    from tamp.arm import certify_edge, certify_path
    from tamp.domains.stack import execute, refine

    _, world, result = geometric_plan(path, seed, search)
    if not result.success:
        return None
    steps = [s for s in result.plan.steps if len(s.trajectory.q) > 1 and s.start_state is not None]

    def edge_by_edge():
        return [all(certify_edge(world, a, b, s.start_state) for a, b in zip(s.trajectory.q[:-1], s.trajectory.q[1:]))
                and (not execute.is_transfer(s) or refine.carry_clear(world, s.start_state, s.trajectory.q))
                for s in steps]

    def as_path():
        return [certify_path(world, s.trajectory.q, s.start_state)
                and (not execute.is_transfer(s) or refine.carry_clear(world, s.start_state, s.trajectory.q))
                for s in steps]

    uncertified = Plan(result.plan.options, tuple(replace(s, trajectory=replace(s.trajectory, certified_in=None))
                                                  for s in result.plan.steps))

    def run_rules():
        return execute.execute(world, world.initial_state(), result.plan).success

    def run_rules_every_edge():
        world.step_collision_free = world.edge_collision_free  # the instance's own: both ends on every segment
        try:
            return execute.execute(world, world.initial_state(), uncertified).success
        finally:
            del world.step_collision_free

    out = {}
    for name, old, new in (("certify", edge_by_edge, as_path), ("execute", run_rules_every_edge, run_rules)):
        times = {"old": [], "new": []}
        verdicts = {"old": None, "new": None}
        for r in range(repeats):
            for way in (("old", "new") if r % 2 == 0 else ("new", "old")):
                dt, v = _seconds(old if way == "old" else new)
                times[way].append(dt)
                verdicts[way] = v
        agree = verdicts["old"] == verdicts["new"]
        out[name] = (statistics.median(times["old"]), statistics.median(times["new"]), agree)
    out["samples"] = int(sum(len(s.trajectory.q) for s in steps))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/execution_check.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("problems", nargs="+", help="problem files (ours or drake-tamp's)")
    ap.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
    ap.add_argument("--search", default="pddl", help="mcts, greedy or pddl (default pddl)")
    ap.add_argument("--repeats", type=int, default=3, help="timings of each way per plan (default 3)")
    args = ap.parse_args(argv)
    print("| problem | seed | samples | certify: edge by edge s | as a path s | ratio | execute: every edge s | "
          "next segment s | ratio | verdicts agree |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    ratios = {"certify": [], "execute": []}
    for path in args.problems:
        for seed in (int(s) for s in args.seeds.split(",")):
            m = measure(path, seed, args.search, args.repeats)
            if m is None:
                print(f"| {path} | {seed} | no plan | | | | | | | |")
                continue
            (c0, c1, ca), (e0, e1, ea) = m["certify"], m["execute"]
            ratios["certify"].append(c0 / c1)
            ratios["execute"].append(e0 / e1)
            print(f"| {path} | {seed} | {m['samples']} | {c0:.3f} | {c1:.3f} | {c0 / c1:.2f} | {e0:.3f} | {e1:.3f} | "
                  f"{e0 / e1:.2f} | {ca and ea} |")
    for name, r in ratios.items():
        if r:
            print(f"{name}: median speed-up {float(np.median(r)):.2f}x over {len(r)} plans")
    return 0


if __name__ == "__main__":
    run_main(main)
