"""Physics verification with and without the bystanders welded (`tamp.domains.stack.sim_build.bystanders`).

Run: python benchmarks/sim_bystanders.py PROBLEM.yaml [PROBLEM.yaml ...] [--seed 0] [--repeats 1]
Each problem (ours or a drake-tamp file) is planned with the geometric sampler (PDDL search, kinematic
verification, 90 s), then its plan is simulated in Drake with every block free and with the bystanders welded,
alternately, `--repeats` times. Printed per problem: blocks, bystanders welded, simulated seconds, the wall
time of each (median), their ratio, and both verdicts (they should agree).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from tamp.cli import run_main
from tamp.domains.stack import sim
from tamp.domains.stack.sim_build import bystanders
from tamp.problem import load_problem


def measure(path: str, seed: int, repeats: int) -> dict | None:
    """One problem's row: None when the geometric sampler finds no plan."""
    import tamp.solver

    problem = load_problem(path, seed=seed)
    world = tamp.solver.domain_of(problem).make_world(problem)
    result = tamp.solver.solve(problem, "geometric", seed=seed, plan_time_limit_s=90, max_iterations=10**9,
                               search="pddl", verify="kinematic", world=world)
    if not result.success:
        return None
    poses = world.initial_state().object_poses
    welded = bystanders(problem, result.plan, {b.name: poses[b.name] for b in problem.blocks})
    walls = {True: [], False: []}
    verdicts = {}
    for _ in range(repeats):
        for weld in (False, True):
            t0 = time.perf_counter()
            res = sim.simulate(problem, result.plan, record=False, weld_bystanders=weld)
            walls[weld].append(time.perf_counter() - t0)
            verdicts[weld] = (res.success, res.reason)
    return {"problem": path, "blocks": len(problem.blocks), "welded": len(welded), "sim_s": res.sim_time_s,
            "free_s": float(np.median(walls[False])), "welded_s": float(np.median(walls[True])),
            "free": verdicts[False], "weld": verdicts[True]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems", nargs="+")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args(argv)
    print(f"{'problem':<48} {'blocks':>6} {'welded':>6} {'sim s':>6} {'free s':>7} {'welded s':>9} {'ratio':>6}  verdicts")
    ratios = []
    for path in args.problems:
        row = measure(path, args.seed, args.repeats)
        if row is None:
            print(f"{path:<48} no plan")
            continue
        ratio = row["welded_s"] / row["free_s"]
        ratios.append(ratio)
        same = "same" if row["free"][0] == row["weld"][0] else "DIFFER"
        print(f"{path[-48:]:<48} {row['blocks']:>6} {row['welded']:>6} {row['sim_s']:>6.1f} {row['free_s']:>7.1f} "
              f"{row['welded_s']:>9.1f} {ratio:>6.2f}  {same}: free {row['free'][0]}, welded {row['weld'][0]}"
              + (f" ({row['weld'][1][:60]})" if row["weld"][1] else ""))
    if ratios:
        print(f"median wall-time ratio, welded / free: {np.median(ratios):.2f} over {len(ratios)} problem(s)")
    return 0


if __name__ == "__main__":
    run_main(main)
