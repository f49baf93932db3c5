"""The figure the README leads with: learned vs geometric (true poses) vs heuristic (true poses, a
goal-progress prior and value) vs uniform samplers on sampled stack_obstacle worlds, same budgets,
ratios in the same run.

Run: python benchmarks/samplers.py [--seeds 100000:100200] [--time-limit 10] [--workers 1]
     [--dataset data/stack_obstacle_7500] [--load N] [--ablate]
--load N runs N busy-loop processes beside the solves; --ablate swaps the parts (proposals x prior and
value, from the learned and the true-pose samplers).
With --dataset, unseen-ness is judged by content: the worlds whose layout (every object's spot)
matches a training world's are counted and the figures repeated for the layout-disjoint ones
(benchmarks/solve.py does the work; seeds alone say nothing, two seeds can draw the same spots).
"""
import sys

if "--seeds" not in sys.argv:
    sys.argv += ["--seeds", "100000:100200"]
if "--samplers" not in sys.argv:
    sys.argv += ["--samplers", "learned,geometric,heuristic,uniform"]

if __name__ == "__main__":
    from solve import main
    from tamp.cli import run_main

    run_main(main)
