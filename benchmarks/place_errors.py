"""Where the learned sampler's place proposals land against the block they should go on, per stack level.

Run: python benchmarks/place_errors.py [--problem problems/tower3.yaml] [--split test] [--seeds 100000:100010 | 1,5,9]
         [--weights learned/weights/stack_hue/model.pt] [--top 4]
Each world is solved with the geometric sampler (true poses; kinematic verification). At the start of each of
its places onto a block, the learned sampler is asked for that place, and its top proposals are compared with
the target block (the xy distance of the proposed release from the target's centre) and with the plan's own
release (the height). Printed per level the block is put at (1 = onto a block on the table): medians, p90, the
share more than 2 cm off in xy and the 10th percentile of the height, so that a target read a level low (the
release a block lower, its xy moved along the camera's ray) shows in the tails.
"""
from __future__ import annotations

import argparse
from collections import defaultdict
from itertools import groupby

import numpy as np
from tqdm import tqdm

from learned.sampler import LearnedGoalSampler
from proposals import level_of
from solve import parse_seeds
from tamp.cli import run_main
from tamp.domains.stack.samplers import sampler_observation
from tamp.domains.stack.world import World
from tamp.problem import load_problem
from tamp.solver import solve


def place_errors(problem, sampler: LearnedGoalSampler, seed: int, top: int) -> list[dict]:
    """One row per (place onto a block in the geometric plan, rank < top): the level it puts the block at
    (1: onto a block on the table), dxy (m) of the proposed release from the target's centre, dz (m) of it
    against the plan's own release (its add_to_stack goal)."""
    world = World(problem)
    result = solve(problem, "geometric", seed=seed, world=world)
    if not result.success:
        return []
    sampler.check_problem(problem)
    size, table_z = problem.blocks[0].size, problem.table.top_z
    rows, prev = [], "none"
    for option, group in groupby(result.plan.steps, key=lambda s: s.action):
        steps = list(group)
        if option.kind == "place" and option.target in problem.block_names:
            start = steps[0].start_state
            X_target = start.object_poses[option.target]
            release = next(s.goal for s in steps if s.label.endswith(":add_to_stack"))
            props = sampler.propose(sampler_observation(world, start, prev), option, top)
            level = level_of(start, option.target, size, table_z) + 1
            for rank, p in enumerate(props[:top]):
                d = p.pose[:3, 3] - X_target[:3, 3]
                rows.append({"seed": seed, "option": str(option), "level": level, "rank": rank,
                             "dxy": float(np.hypot(d[0], d[1])), "dz": float(p.pose[2, 3] - release[2, 3])})
        prev = option.labels()[-1]
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="problems/tower3.yaml")
    ap.add_argument("--split", default=None)
    ap.add_argument("--seeds", default="100000:100010")
    ap.add_argument("--weights", default="stack_hue")
    ap.add_argument("--top", type=int, default=4)
    args = ap.parse_args(argv)
    sampler = LearnedGoalSampler.load(args.weights)
    rows = []
    for seed in tqdm(parse_seeds(args.seeds), desc="worlds"):
        problem = load_problem(args.problem, seed=seed, **({"split": args.split} if args.split else {}))
        rows += place_errors(problem, sampler, seed, args.top)
    by_level = defaultdict(list)
    for r in rows:
        by_level[(r["level"], r["rank"] == 0)].append(r)
    print(f"{args.problem}, seeds {args.seeds}, weights {args.weights}: places onto a block, against the target "
          f"and the geometric plan's release")
    print(f"{'place level':>22} {'proposals':>10} {'dxy median cm':>14} {'dxy p90 cm':>11} {'dxy > 2 cm':>11} {'dz median cm':>13} {'dz p10 cm':>10}")
    for (level, first), rs in sorted(by_level.items()):
        dxy, dz = 100 * np.array([r["dxy"] for r in rs]), 100 * np.array([r["dz"] for r in rs])
        name = f"{level} ({'top-ranked' if first else f'ranks 2-{args.top}'})"
        print(f"{name:>22} {len(rs):>10} {np.median(dxy):>14.1f} {np.percentile(dxy, 90):>11.1f} {np.mean(dxy > 2):>11.0%} "
              f"{np.median(dz):>13.1f} {np.percentile(dz, 10):>10.1f}")
    return 0


if __name__ == "__main__":
    run_main(main)
