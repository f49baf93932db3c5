"""Time Fast Downward's search configurations on the first skeleton of problems (no refinement, no motion).

Run: python benchmarks/skeleton_search.py PROBLEM.yaml [PROBLEM.yaml ...] [--timeout 20]
For each problem (ours or a drake-tamp file) the domain's PDDL model from its start state, with the geometric
sampler's costs (none: every action costs 1, so a shorter skeleton is a cheaper one), is planned once by each
configuration: the optimal A* on h^max (`FD_SEARCH`, what a small grounding gets), weighted A* on FF
(`FD_BIG`, what a big one gets) and greedy FF search (`FD_GREEDY`, its fallback), each in its own Fast Downward
call under `--timeout`. Printed per problem: its state atoms, and per configuration the seconds, the status and
the skeleton's length; then per configuration how many it solved, and their median seconds and length.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path


def first_skeleton_problem(path: str):
    """(the unified-planning problem of `path`'s first skeleton, its number of state atoms)."""
    from tamp.pddl.planner import SkeletonPlanner
    from tamp.problem import load_problem
    from tamp.registry import domain_of

    problem = load_problem(path, seed=0)
    domain = domain_of(problem)
    world = domain.make_world(problem)
    model = domain.pddl_model(problem)
    planner = SkeletonPlanner(model, model.facts(domain.symbolic_state(world, world.initial_state())), {},
                              engine="fast-downward")
    return planner.task([]), len(planner.atoms)


def label(path: str) -> str:
    """A problem's name in the table: SET/FILE for a file of a drake-tamp split folder, else the file's name."""
    p = Path(path)
    return f"{p.parent.parent.name}/{p.name}" if p.parent.name in ("test", "train") else p.name


def main(argv: list[str] | None = None) -> int:
    from tamp.cli import UserError
    from tamp.pddl import planner as skeleton_planner
    from tamp.problem import ProblemError

    ap = argparse.ArgumentParser(prog="python benchmarks/skeleton_search.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("problems", nargs="+", help="problem files (ours or drake-tamp's)")
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds per Fast Downward call (default 20)")
    args = ap.parse_args(argv)
    configs = {"optimal A* h^max": skeleton_planner.FD_SEARCH, "weighted A* FF": skeleton_planner.FD_BIG,
               "greedy FF": skeleton_planner.FD_GREEDY}
    print("| problem | atoms | " + " | ".join(f"{name}: s, length" for name in configs) + " |")
    print("|---|---:|" + "---|" * len(configs))
    runs = []
    for path in args.problems:
        try:
            problem, atoms = first_skeleton_problem(path)
        except (ProblemError, UserError) as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
        cells, got = [], []
        for search in configs.values():
            start = time.perf_counter()
            result = skeleton_planner.solve_fast_downward(problem, search, args.timeout)
            seconds = time.perf_counter() - start
            length = len(result.plan.actions) if result.plan is not None else None
            got.append((seconds, length))
            cells.append(f"{seconds:.2f}, {length}" if length is not None else f"{seconds:.2f}, {result.status.name}")
        print(f"| {label(path)} | {atoms} | " + " | ".join(cells) + " |")
        runs.append(got)
    for i, name in enumerate(configs):
        solved = [run[i] for run in runs if run[i][1] is not None]
        print(f"{name}: solved {len(solved)} of {len(runs)}" + (
            f", median {statistics.median(s for s, _ in solved):.2f} s, median length "
            f"{statistics.median(n for _, n in solved):g}" if solved else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
