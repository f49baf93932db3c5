"""Solve sampled worlds with each sampler and print success, plan time, motion and IK calls, memory.

Run: python benchmarks/solve.py --seeds 0:100 [--samplers geometric,uniform] [--time-limit 10]
     [--problem problems/stack_obstacle.yaml] [--split train|test] [--verify kinematic|physics] [--workers 2] [--dataset data/stack_obstacle_7500]
Each solve runs in a fresh worker process (so peak RSS is that of one solve process). With
--dataset, the worlds that share a layout with a training world (every object on the same spot,
tamp.datagen.layouts) are counted, and the table is repeated for the layout-disjoint worlds. A sampler
that refuses a problem (the learned sampler, given objects its weights do not know) counts as failing
on it, and its one-line reason is printed once.
"""
from __future__ import annotations

import argparse
import resource
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from tqdm import tqdm


def parse_seeds(text: str) -> list[int]:
    """'0:100' -> 0..99; '1,5,9' -> those."""
    if ":" in text:
        a, b = text.split(":")
        return list(range(int(a), int(b)))
    return [int(s) for s in text.split(",") if s]


def one(job: tuple[str, str, int, float, str, str | None, str]) -> dict:
    """Solve one seeded world in this (fresh) process; return its figures (a sampler's refusal of the
    problem, a UserError, is a failure with refused=True)."""
    problem_path, sampler, seed, time_limit, search, split, verify = job
    from tamp.cli import UserError
    from tamp.plan import SearchStats
    from tamp.problem import load_problem
    from tamp.solve import solve

    t = time.perf_counter()
    try:
        result = solve(load_problem(problem_path, seed=seed, split=split), sampler, seed=seed,
                       plan_time_limit_s=time_limit, search=search, verify=verify)
    except UserError as err:
        return {"sampler": sampler, "seed": seed, "success": False, "solved": False, "reason": str(err),
                "refused": True, "wall_s": time.perf_counter() - t, **SearchStats().as_dict(),
                "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    return {"sampler": sampler, "seed": seed, "success": result.success, "solved": result.solved,
            "reason": result.reason, "refused": False, "wall_s": time.perf_counter() - t, **result.stats.as_dict(),
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def layout_shared(problem_path: str, seeds: list[int], dataset: str) -> set[int]:
    """The seeds whose world shares its layout with one of the dataset's training worlds."""
    from tamp.datagen import open_dataset
    from tamp.datagen.layouts import shares_layout, training_layouts
    from tamp.problem import load_problem

    names, train, _ = training_layouts(open_dataset(dataset, verify_hash=False))
    return {s for s in seeds if shares_layout(load_problem(problem_path, seed=s), names, train)}


def report(rows: list[dict], sampler: str) -> str:
    r = [x for x in rows if x["sampler"] == sampler]
    ok = [x for x in r if x["success"]]
    pt = np.array([x["plan_time_s"] for x in ok]) if ok else np.array([np.nan])
    mc = np.median([x["motion_calls"] for x in ok]) if ok else float("nan")
    ik = np.median([x["ik_calls"] for x in ok]) if ok else float("nan")
    infeas = sum(x["infeasible_proposals"] for x in r) / max(1, sum(x["proposals_checked"] for x in r))
    rss = max(x["peak_rss_mb"] for x in r)
    return (f"{sampler:10s} {len(ok):4d}/{len(r):<4d} {len(ok) / len(r):6.1%}  {np.median(pt):8.2f} "
            f"{np.percentile(pt, 95):8.2f}  {mc:8.1f} {ik:8.1f}  {infeas:7.1%}  {rss:8.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="problems/stack_obstacle.yaml")
    ap.add_argument("--seeds", default="0:100")
    ap.add_argument("--split", choices=("train", "test"), default=None,
                    help="training worlds (the default) or held-out ones (stack_random.yaml's held-out colours)")
    ap.add_argument("--samplers", default="geometric,uniform")
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--verify", choices=("kinematic", "physics"), default="kinematic",
                    help="how an executed plan is verified: the fast kinematic rules (default) or the physics simulator")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--search", default="mcts", help="mcts or greedy")
    ap.add_argument("--dataset", help="a training dataset: report the worlds sharing a layout with it")
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    shared = layout_shared(args.problem, seeds, args.dataset) if args.dataset else set()
    samplers = args.samplers.split(",")
    jobs = [(args.problem, s, seed, args.time_limit, args.search, args.split, args.verify)
            for s in samplers for seed in seeds]
    rows = []
    with ProcessPoolExecutor(max_workers=args.workers, max_tasks_per_child=1) as pool:
        for row in tqdm(pool.map(one, jobs), total=len(jobs), desc="solving"):
            rows.append(row)
    split = f", {args.split} split" if args.split else ""
    print(f"\n{args.problem}{split}, seeds {args.seeds}, {args.search} search, {args.verify} verification, "
          f"time limit {args.time_limit:g} s, "
          f"{args.workers} worker(s)")
    print("times and calls are medians over solved worlds; infeasible = share of proposals that failed "
          "geometric verification")
    print(f"{'sampler':10s} {'success':>9s} {'rate':>6s}  {'plan_s':>8s} {'p95_s':>8s}  {'motion':>8s} "
          f"{'ik':>8s}  {'infeas':>7s}  {'peak_MB':>8s}")
    for s in samplers:
        print(report(rows, s))
    if args.dataset:
        print(f"\n{len(shared)} of {len(seeds)} worlds share a layout with a training world of {args.dataset}; "
              f"the {len(seeds) - len(shared)} layout-disjoint worlds:")
        disjoint = [x for x in rows if x["seed"] not in shared]
        for s in samplers:
            if any(x["sampler"] == s for x in disjoint):
                print(report(disjoint, s))
    by = {s: [x for x in rows if x["sampler"] == s] for s in samplers}
    if "learned" in by and "geometric" in by:
        def med(s, key):
            ok = [x[key] for x in by[s] if x["success"]]
            return float(np.median(ok)) if ok else float("nan")
        rate = lambda s: np.mean([x["success"] for x in by[s]])
        print(f"learned/geometric: success {rate('learned') / max(rate('geometric'), 1e-9):.2f}x, "
              f"plan time {med('learned', 'plan_time_s') / med('geometric', 'plan_time_s'):.2f}x, "
              f"motion calls {med('learned', 'motion_calls') / med('geometric', 'motion_calls'):.2f}x, "
              f"IK calls {med('learned', 'ik_calls') / med('geometric', 'ik_calls'):.2f}x")
    if "geometric" in by and len(by) > 1:
        # Worlds where some choices fail: the geometric sampler (true poses) met at least one proposal
        # that failed verification there (a grasp or place blocked by the obstacle, the arm or reach).
        hard = {x["seed"] for x in by["geometric"] if x["infeasible_proposals"] > 0}
        print(f"\nworlds where some choices fail (the geometric sampler met an infeasible proposal): "
              f"{len(hard)}/{len(seeds)}")
        for s in samplers:
            r = [x for x in by[s] if x["seed"] in hard and not x["refused"]]
            if r:
                print(f"  {s:10s} success {sum(x['success'] for x in r)}/{len(r)}, infeasible proposals per world "
                      f"{np.mean([x['infeasible_proposals'] for x in r]):.2f}, motion calls per world "
                      f"{np.mean([x['motion_calls'] for x in r]):.1f}")
    for s in samplers:
        refusals = sorted({x["reason"] for x in rows if x["sampler"] == s and x["refused"]})
        for reason in refusals:
            n = sum(x["reason"] == reason for x in rows if x["sampler"] == s)
            print(f"  {s} refused {n} world(s): {reason}")
    fails = [x for x in rows if not x["success"] and not x["refused"]]
    for x in fails[:15]:
        print(f"  failed: {x['sampler']} seed {x['seed']}: {x['reason']}")


if __name__ == "__main__":
    main()
