"""Record, or check against a record, a fingerprint of every shipped problem's plan: same seed, same plan.

Run: python benchmarks/recorded_plans.py --write results/recorded_plans.json   (record on the current code)
     python benchmarks/recorded_plans.py --check results/recorded_plans.json   (exit 1 on any difference)
     [--problems stack_obstacle,tower3] [--samplers geometric,learned]

Each shipped problem (seed 0, its default arm) is solved with each sampler (kinematic verification, default
budgets); the fingerprint is the SHA-256 of every step's waypoints, timed samples and gripper opening, so a
refactoring that keeps the fingerprints keeps the plans bit for bit on this machine (floating point may differ
on another CPU: record and check on the same one).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from tamp.cli import run_main
from tamp.problem import load_problem, problem_file
from tamp.solver import solve

ROOT = Path(__file__).resolve().parents[1]
UR5_PROBLEMS = ("stack_obstacle", "tower3", "stack_random", "explicit_scene", "blocksworld_example", "stack_broad")


def plan_fingerprint(plan) -> str:
    """16 hex digits of the SHA-256 of every step's waypoints, trajectory (t, q) and gripper opening."""
    h = hashlib.sha256()
    for step in () if plan is None else plan.steps:
        for values in (step.waypoints, step.trajectory.q, step.trajectory.t):
            h.update(np.ascontiguousarray(values, dtype=float).tobytes())
        h.update(repr(float(step.gripper)).encode())
    return h.hexdigest()[:16]


def record(problems: list[str], samplers: list[str]) -> dict:
    """{problem/sampler: [solved, steps, fingerprint]} for seed 0."""
    out = {}
    for name in problems:
        for sampler in samplers:
            result = solve(load_problem(problem_file(name), seed=0), sampler, seed=0, verify="kinematic")
            steps = 0 if result.plan is None else len(result.plan.steps)
            out[f"{name}/{sampler}"] = [bool(result.success), steps, plan_fingerprint(result.plan)]
            print(f"{name}/{sampler}: {out[f'{name}/{sampler}']}", file=sys.stderr)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--write", type=Path, help="record the fingerprints to this JSON file")
    what.add_argument("--check", type=Path, help="compare with the fingerprints of this JSON file")
    ap.add_argument("--problems", default=",".join(UR5_PROBLEMS))
    ap.add_argument("--samplers", default="geometric,learned")
    args = ap.parse_args(argv)
    found = record(args.problems.split(","), args.samplers.split(","))
    if args.write:
        args.write.write_text(json.dumps(found, indent=1) + "\n")
        print(f"wrote {args.write}")
        return 0
    expected = json.loads(args.check.read_text())
    differ = [k for k in found if k in expected and expected[k] != found[k]]
    for key in found:
        mark = "missing from the record" if key not in expected else "DIFFERS" if key in differ else "same"
        print(f"{key:40s} {mark}: {found[key]}" + (f" (recorded {expected[key]})" if key in differ else ""))
    print(f"{len(found) - len(differ)} of {len(found)} the same as {args.check}")
    return 1 if differ else 0


if __name__ == "__main__":
    run_main(main)
