"""Plan the same problems with two checkouts of this repository, alternating, and compare their planning.

Run: python benchmarks/ab.py --old DIR --new DIR PROBLEM.yaml [PROBLEM.yaml ...] [--sampler geometric]
     [--search pddl] [--time-limit 90] [--seed 0]
Each problem (ours or a drake-tamp file) is solved once by each checkout's code (`DIR` a checkout, e.g. a
`git worktree add --detach DIR REV`), in a fresh process per solve, the order alternating from one problem to
the next so that both meet the same load. Verification is kinematic (the domain's execution rules), the
iteration budget lifted so the time limit decides, as in benchmarks/blocksworld.py. Printed per problem: each
side's verdict, plan time and motion calls; then, over the problems both solved, the median plan time of each
and the median of the per-problem ratios old / new.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from tqdm import tqdm

SOLVE = """
import json, sys
import tamp.solver
from tamp.problem import load_problem
path, sampler, search, limit, seed = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), int(sys.argv[5])
problem = load_problem(path, seed=seed)
r = tamp.solver.solve(problem, sampler, seed=seed, plan_time_limit_s=limit, max_iterations=10**9, search=search,
                      verify="kinematic")
print(json.dumps({"success": bool(r.success), "time_s": r.stats.plan_time_s, "motion_calls": r.stats.motion_calls}))
"""


def solve_with(checkout: Path, problem: str, args: argparse.Namespace) -> dict:
    """One solve by the code of `checkout`, in a fresh interpreter: {'success', 'time_s', 'motion_calls'}."""
    env = {**os.environ, "PYTHONPATH": str(checkout), "OMP_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", SOLVE, problem, args.sampler, args.search, str(args.time_limit),
                          str(args.seed)], env=env, capture_output=True, text=True, cwd=checkout)
    if out.returncode != 0:
        tail = (out.stderr.strip().splitlines() or ["no output"])[-1]
        return {"success": False, "time_s": None, "motion_calls": None, "error": tail}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/ab.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("problems", nargs="+", help="problem files (ours or drake-tamp's)")
    ap.add_argument("--old", type=Path, required=True, help="the baseline checkout")
    ap.add_argument("--new", type=Path, required=True, help="the checkout compared with it")
    ap.add_argument("--sampler", default="geometric")
    ap.add_argument("--search", default="pddl")
    ap.add_argument("--time-limit", type=float, default=90.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    for side in (args.old, args.new):
        if not (side / "tamp" / "__init__.py").is_file():
            print(f"error: {side}: not a checkout of this repository (no tamp/__init__.py)", file=sys.stderr)
            return 2
    print("| problem | old | old s | old calls | new | new s | new calls | old / new |")
    print("|---|---|---|---|---|---|---|---|")
    both = []
    for i, problem in enumerate(tqdm(args.problems, desc="ab", unit="problem")):
        order = ("old", "new") if i % 2 == 0 else ("new", "old")
        got = {side: solve_with(getattr(args, side), problem, args) for side in order}
        o, n = got["old"], got["new"]
        ratio = o["time_s"] / n["time_s"] if o["success"] and n["success"] else None
        if ratio is not None:
            both.append((o["time_s"], n["time_s"], ratio))

        def cell(r: dict) -> str:
            return ("solved" if r["success"] else r.get("error", "unsolved")) + " | " + (
                "-" if r["time_s"] is None else f"{r['time_s']:.2f}") + f" | {r['motion_calls']}"
        print(f"| {Path(problem).name} | {cell(o)} | {cell(n)} | {'-' if ratio is None else f'{ratio:.2f}'} |")
    if both:
        print(f"both solved {len(both)} of {len(args.problems)}: median plan time old "
              f"{statistics.median(b[0] for b in both):.2f} s, new {statistics.median(b[1] for b in both):.2f} s; "
              f"median ratio old / new {statistics.median(b[2] for b in both):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
