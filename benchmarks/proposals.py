"""How close the learned sampler's pick proposals land to the true blocks, on unseen worlds.

Run: python benchmarks/proposals.py [--seeds 100000:100010] [--weights learned/weights/model.pt]
Prints the median / p90 distance (cm) of the top-ranked and of the best of k proposals from the
true block centre, and the share within the grasp tolerance (tamp.domains.stack.contact.GRASP_TOL_X).
"""
import argparse

import numpy as np
from tqdm import tqdm

from learned.sampler import WEIGHTS, LearnedGoalSampler
from tamp.domains.stack import contact as physics
from tamp.domains.stack.options import Action
from tamp.problem import load_problem
from tamp.domains.stack.samplers import sampler_observation
from tamp.domains.stack.world import World


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="problems/stack_obstacle.yaml")
    ap.add_argument("--seeds", default="100000:100010")
    ap.add_argument("--weights", default=str(WEIGHTS))
    ap.add_argument("--k", type=int, default=8)
    args = ap.parse_args()
    lo, hi = map(int, args.seeds.split(":"))
    sampler = LearnedGoalSampler.load(args.weights)
    top, best = [], []
    for seed in tqdm(range(lo, hi), desc="worlds"):
        world = World(load_problem(args.problem, seed=seed))
        state = world.initial_state()
        obs = sampler_observation(world, state)
        for block in world.problem.block_names:
            centre = state.block_poses[block][:2, 3]
            d = [np.linalg.norm(p.pose[:2, 3] - centre) for p in sampler.propose(obs, Action("pick", block), args.k)]
            top.append(d[0])
            best.append(min(d))
    top, best = np.array(top) * 100, np.array(best) * 100
    tol = physics.GRASP_TOL_X * 100
    print(f"{len(top)} blocks on {hi - lo} worlds, pick proposals vs the true block centre (xy):")
    print(f"  top-ranked: median {np.median(top):.2f} cm, p90 {np.percentile(top, 90):.2f} cm, "
          f"within {tol:.1f} cm {np.mean(top <= tol):.0%}")
    print(f"  best of {args.k}: median {np.median(best):.2f} cm, p90 {np.percentile(best, 90):.2f} cm, "
          f"within {tol:.1f} cm {np.mean(best <= tol):.0%}")


if __name__ == "__main__":
    main()
