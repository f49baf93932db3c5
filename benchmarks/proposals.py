"""How close the learned sampler's pick proposals land to a feasible grasp of the right block, on unseen worlds.

Run: python benchmarks/proposals.py [--problem problems/stack_obstacle.yaml] [--split test]
         [--seeds 100000:100010] [--weights learned/weights/model.pt] [--k 8]
Prints, for the top-ranked and for the best of k proposals: the xy distance (cm) from the true block
centre (median, p90, share within the grasp tolerance tamp.domains.stack.contact.GRASP_TOL_X), the
yaw error (deg) against the block's faces modulo the quarter turn, and the share within both 1.5 cm
and 5 deg; for the top-ranked also how that share depends on the block's yaw.
"""
import argparse

import numpy as np
from tqdm import tqdm

from learned.sampler import WEIGHTS, LearnedGoalSampler
from tamp.cli import run_main
from tamp.domains.stack import contact as physics
from tamp.domains.stack.options import Action
from tamp.domains.stack.samplers import sampler_observation, yaw_of
from tamp.domains.stack.world import World
from tamp.problem import load_problem

POS_CM, YAW_DEG = 1.5, 5.0  # "on a feasible grasp": within 1.5 cm and 5 deg


def face_yaw_error_deg(tcp_yaw: float, block_yaw: float) -> float:
    """The angle (deg) from a top-down grasp's yaw to the nearest face-aligned grasp of a cube (mod 90 deg)."""
    d = (tcp_yaw - block_yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4
    return float(np.degrees(abs(d)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="problems/stack_obstacle.yaml")
    ap.add_argument("--split", default=None, help="train or test worlds of a problem file that has splits")
    ap.add_argument("--seeds", default="100000:100010")
    ap.add_argument("--weights", default=str(WEIGHTS))
    ap.add_argument("--k", type=int, default=8)
    args = ap.parse_args(argv)
    lo, hi = map(int, args.seeds.split(":"))
    sampler = LearnedGoalSampler.load(args.weights)
    rows = []  # (top xy cm, top yaw deg, best xy cm, best-on-grasp, block yaw rad)
    for seed in tqdm(range(lo, hi), desc="worlds"):
        problem = load_problem(args.problem, seed=seed, **({"split": args.split} if args.split else {}))
        sampler.check_problem(problem)  # a prompted model learns the world's colours and goal here
        world = World(problem)
        state = world.initial_state()
        obs = sampler_observation(world, state)
        for block in problem.block_names:
            X = state.block_poses[block]
            props = sampler.propose(obs, Action("pick", block), args.k)
            xy = [100 * np.linalg.norm(p.pose[:2, 3] - X[:2, 3]) for p in props]
            yaw = [face_yaw_error_deg(yaw_of(p.pose), yaw_of(X)) for p in props]
            on = [a <= POS_CM and b <= YAW_DEG for a, b in zip(xy, yaw)]
            rows.append((xy[0], yaw[0], min(xy), any(on), yaw_of(X), on[0]))
    top, top_yaw, best, best_on, block_yaw, top_on = (np.array(c, float) for c in zip(*rows))
    tol = physics.GRASP_TOL_X * 100
    print(f"{len(top)} blocks on {hi - lo} worlds of {args.problem}{f' ({args.split} split)' if args.split else ''}, "
          f"pick proposals vs the true block:")
    print(f"  top-ranked: xy median {np.median(top):.2f} cm, p90 {np.percentile(top, 90):.2f} cm, "
          f"within {tol:.1f} cm {np.mean(top <= tol):.0%}; yaw error median {np.median(top_yaw):.1f} deg, "
          f"p90 {np.percentile(top_yaw, 90):.1f} deg; within {POS_CM} cm and {YAW_DEG:.0f} deg {np.mean(top_on):.0%}")
    print(f"  best of {args.k}: xy median {np.median(best):.2f} cm, within {POS_CM} cm and {YAW_DEG:.0f} deg "
          f"(some proposal) {np.mean(best_on):.0%}")
    folded = np.abs((block_yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4)
    small = folded <= np.radians(6)
    if small.any() and (~small).any():
        print(f"  top-ranked on a grasp: blocks turned <= 6 deg from a face {np.mean(top_on[small]):.0%} "
              f"({small.sum()}), turned more {np.mean(top_on[~small]):.0%} ({(~small).sum()})")
    return 0


if __name__ == "__main__":
    run_main(main)
