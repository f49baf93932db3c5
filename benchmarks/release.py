"""Where a released block stands and where it topples, in Drake's simulator: the physics behind the release rules.

Run: python benchmarks/release.py [--offsets 0.5,1,1.25,1.5,1.75,2,2.25] [--drops 0.3,0.5,1,2,3] [--direction along|diagonal]

The default scene's verified plan (problems/stack_obstacle.yaml, seed 0, geometric: pick yellow, place it on
green) is run in physics (tamp.domains.stack.sim.simulate) with its support block moved under it, so that
yellow is released `offset` cm off green's centre (along green's x axis, or diagonally), and green made
shorter, so that yellow falls `drop` cm onto it (the plan's own release is refine.GUARDED_DROP above green's top). Printed:
for each drop, whether yellow stands on green at each offset, and how far it came to rest from where it was
released (the landing's drift). The kinematic release rules (tamp/domains/stack/contact.py) must accept
nothing this table topples.
"""
from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/release.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--offsets", type=floats, default=floats("0.5,1,1.25,1.5,1.75,2,2.25"), help="cm off centre")
    ap.add_argument("--drops", type=floats, default=floats("0.3,0.5,1,2,3"), help="cm above the support's top")
    ap.add_argument("--direction", choices=("along", "diagonal"), default="along")
    args = ap.parse_args(argv)
    from tqdm import tqdm

    from tamp.cli import UserError

    from tamp.domains.stack import refine, sim
    from tamp.problem import load_problem
    from tamp.solver import solve

    if min(args.drops) < 0.2:
        raise UserError(f"--drops: expected drops of at least 0.2 cm, got {min(args.drops):g}")
    problem = load_problem(ROOT / "problems/stack_obstacle.yaml", seed=0)
    result = solve(problem, "geometric", seed=0)
    place = next(s.action for s in result.plan.steps if s.action.kind == "place")
    top, support = place.block, place.target
    spec = problem.block(support)
    unit = np.array([1.0, 0.0]) if args.direction == "along" else np.array([1.0, 1.0]) / np.sqrt(2)
    c, s = np.cos(spec.yaw), np.sin(spec.yaw)
    unit = np.array([[c, -s], [s, c]]) @ unit  # along green's own axes

    rows = {}
    cells = [(drop, off) for drop in args.drops for off in args.offsets]
    for drop, off in tqdm(cells, desc="releases", unit="run"):
        lower = drop / 100 - refine.GUARDED_DROP  # green this much shorter: yellow falls this much further
        dx, dy = -unit * off / 100  # the support moves, the release stays: yellow is `off` cm off green's centre
        dims = list(spec.dims)
        dims[2] -= lower
        x, y, z = spec.position
        moved = replace(spec, size=tuple(dims), position=(x + dx, y + dy, z - lower / 2))
        scene = replace(problem, blocks=tuple(moved if b.name == support else b for b in problem.blocks))
        res = sim.simulate(scene, result.plan, record=False)
        P, Q = res.final_poses[top], res.final_poses[support]
        rest = float(np.linalg.norm(P[:2, 3] - Q[:2, 3])) * 100
        stands = P[2, 3] > Q[2, 3] + dims[2] / 2 and abs(P[2, 2]) > 0.99
        rows[(drop, off)] = (stands, rest - off)

    print(f"yellow released over green ({args.direction} green's axis), {problem.name}: stands (drift of its "
          "rest from the release, cm) or TOPPLES")
    print("| drop cm | " + " | ".join(f"{o:g} cm off" for o in args.offsets) + " |")
    print("|---|" + "---|" * len(args.offsets))
    for drop in args.drops:
        cells = [f"stands ({rows[(drop, o)][1]:+.2f})" if rows[(drop, o)][0] else "TOPPLES" for o in args.offsets]
        print(f"| {drop:g} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    from tamp.cli import run_main

    run_main(main)
