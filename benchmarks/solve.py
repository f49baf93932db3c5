"""Solve sampled worlds with each sampler and print success, plan time, motion and IK calls, memory.

Run: python benchmarks/solve.py --seeds 0:100 [--samplers geometric,uniform] [--time-limit 10]
     [--problem problems/stack_obstacle.yaml] [--split train|test] [--verify kinematic|physics] [--workers 2]
     [--dataset data/stack_obstacle_7500] [--load N] [--ablate] [--set FIELD=VALUE ...] [--weights W.pt]
Each solve runs in a fresh worker process (so peak RSS is that of one solve process). With
--dataset, the worlds that share a layout with a training world (every object on the same spot,
tamp.datagen.layouts) are counted, and the table is repeated for the layout-disjoint worlds. A sampler
that refuses a problem (the learned sampler, given objects its weights do not know) counts as failing
on it, and its one-line reason is printed once. A sampler is a name (learned, geometric, heuristic, uniform) or PROPOSALS/SCORES, the proposals of one
and the prior and value of another (tamp.composite): `--ablate` runs the swaps of the learned and the
true-pose parts. `--load N` runs N busy-loop processes beside the solves (benchmarks/load.py);
`--set` overrides a SearchConfig field (e.g. --set k=4).
"""
from __future__ import annotations

import argparse
import json
import resource
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from tqdm import tqdm

from load import busy_load
from tamp.search import SearchConfig


def parse_seeds(text: str) -> list[int]:
    """'0:100' -> 0..99; '1,5,9' -> those."""
    if ":" in text:
        a, b = text.split(":")
        return list(range(int(a), int(b)))
    return [int(s) for s in text.split(",") if s]


ABLATION = ("geometric", "learned", "geometric/learned", "learned/geometric", "heuristic", "learned/heuristic")


def run_fresh(fn, jobs: list, workers: int, desc: str) -> list:
    """fn(job) for every job, in order, each in a fresh worker process (so a job's peak RSS is its own and
    no state leaks between jobs), with a progress bar."""
    with ProcessPoolExecutor(max_workers=workers, max_tasks_per_child=1) as pool:
        return list(tqdm(pool.map(fn, jobs), total=len(jobs), desc=desc))


def write_json_lines(path: str, rows: list[dict]) -> None:
    """The rows as JSON lines (one object per line), for --out."""
    with open(path, "w") as f:
        f.writelines(json.dumps(r) + "\n" for r in rows)


def build_sampler(spec: str, seed: int, domain: str, weights: str | None = None):
    """A sampler by name, or "PROPOSALS/SCORES": a CompositeSampler of the two named samplers (the learned
    one from `weights` when given, else the domain's shipped weights)."""
    from tamp.solver import make_sampler

    def named(name: str):
        return make_sampler(name, seed, domain, weights=weights if name == "learned" else None)

    if "/" not in spec:
        return named(spec)
    from tamp.composite import CompositeSampler

    proposals, scores = spec.split("/")
    return CompositeSampler(named(proposals), named(scores))


def where_motion_goes(result, diagnosis) -> dict:
    """Motion calls split by what their refinement became: the plan's options, feasible options off the
    plan (explored, not used), and proposals that failed verification (`diagnosis.motion`: each attempt's
    end state and motion calls; a plan's options end in the end states of the attempts they came from)."""
    out = {"motion_plan": 0, "motion_explored": 0, "motion_failed": 0}
    if result is None:  # refused before any search
        return out
    chosen = {id(o.end_state) for o in (result.outcome.options if result.outcome is not None else ())}
    for ok, end_state, calls in diagnosis.motion:
        out[("motion_plan" if id(end_state) in chosen else "motion_explored") if ok else "motion_failed"] += calls
    return out


def geometric_plan(path: str, seed: int = 0, search: str = "pddl", time_limit: float = 90.0):
    """(problem, world, SolveResult) of one problem file (ours or a drake-tamp one) planned with the geometric
    sampler and kinematic verification, the iteration budget lifted so that `time_limit` decides."""
    import tamp.solver
    from tamp.problem import load_problem

    problem = load_problem(path, seed=seed)
    world = tamp.solver.domain_of(problem).make_world(problem)
    result = tamp.solver.solve(problem, "geometric", seed=seed, plan_time_limit_s=time_limit, max_iterations=10**9,
                               search=search, verify="kinematic", world=world)
    return problem, world, result


def one(job: tuple) -> dict:
    """Solve one seeded world in this (fresh) process; return its figures (a sampler's refusal of the
    problem, a UserError, is a failure with refused=True)."""
    problem_path, sampler, seed, time_limit, search, settings, split, verify, weights = job
    from tamp.cli import UserError
    from tamp.diagnosis import Diagnosis
    from tamp.registry import domain_of
    from tamp.plan import SearchStats
    from tamp.problem import load_problem
    from tamp.search import SearchConfig
    from tamp.solver import solve

    t = time.perf_counter()
    problem = load_problem(problem_path, seed=seed, split=split)
    config = SearchConfig(plan_time_limit_s=time_limit, **settings)
    diagnosis = Diagnosis(motion=[])
    try:
        result = solve(problem, build_sampler(sampler, seed, domain_of(problem).name, weights), seed=seed, config=config,
                       search=search, verify=verify, diagnosis=diagnosis)
    except UserError as err:
        return {"sampler": sampler, "seed": seed, "success": False, "solved": False, "reason": str(err),
                "refused": True, "wall_s": time.perf_counter() - t, **SearchStats().as_dict(),
                **where_motion_goes(None, diagnosis), "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    motion = where_motion_goes(result, diagnosis)
    return {"sampler": sampler, "seed": seed, "success": result.success, "solved": result.solved,
            "reason": result.reason, "refused": False, "wall_s": time.perf_counter() - t, **result.stats.as_dict(),
            **motion,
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
    return (f"{sampler:18s} {len(ok):4d}/{len(r):<4d} {len(ok) / len(r):6.1%}  {np.median(pt):8.2f} "
            f"{np.percentile(pt, 95):8.2f}  {mc:8.1f} {ik:8.1f}  {infeas:7.1%}  {rss:8.0f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="problems/stack_obstacle.yaml")
    ap.add_argument("--seeds", default="0:100")
    ap.add_argument("--split", choices=("train", "test"), default=None,
                    help="training worlds (the default) or held-out ones (stack_random.yaml's held-out colours)")
    ap.add_argument("--samplers", default="geometric,uniform")
    ap.add_argument("--weights", default=None, help="the learned sampler's weights (default: the shipped ones)")
    ap.add_argument("--time-limit", type=float, default=SearchConfig.plan_time_limit_s)
    ap.add_argument("--verify", choices=("kinematic", "physics"), default="kinematic",
                    help="how an executed plan is verified: the fast kinematic rules (default) or the physics simulator")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--search", default="mcts", help="mcts or greedy")
    ap.add_argument("--dataset", help="a training dataset: report the worlds sharing a layout with it")
    ap.add_argument("--load", type=int, default=0, help="busy-loop processes to run beside the solves")
    ap.add_argument("--ablate", action="store_true", help="proposals x prior/value from each source: "
                    + ", ".join(ABLATION))
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="a SearchConfig override")
    args = ap.parse_args(argv)
    seeds = parse_seeds(args.seeds)
    from tamp.problem import load_problem

    load_problem(args.problem, seed=seeds[0], **({"split": args.split} if args.split else {}))  # a bad file: one line, now
    shared = layout_shared(args.problem, seeds, args.dataset) if args.dataset else set()
    samplers = list(ABLATION) if args.ablate else args.samplers.split(",")
    settings = {k: float(v) if "." in v else int(v) for k, v in (kv.split("=", 1) for kv in args.set)}
    # interleaved by world, so that a change of the machine's load falls on every sampler alike
    jobs = [(args.problem, s, seed, args.time_limit, args.search, settings, args.split, args.verify, args.weights)
            for seed in seeds for s in samplers]
    with busy_load(args.load):
        rows = run_fresh(one, jobs, args.workers, "solving")
    split = f", {args.split} split" if args.split else ""
    print(f"\n{args.problem}{split}, seeds {args.seeds}, {args.search} search, {args.verify} verification, "
          f"time limit {args.time_limit:g} s, "
          f"{args.workers} worker(s), {args.load} busy-loop process(es) beside"
          + (f", search settings {settings}" if settings else ""))
    print("times and calls are medians over solved worlds; infeasible = share of proposals that failed "
          "geometric verification")
    print(f"{'sampler':18s} {'success':>9s} {'rate':>6s}  {'plan_s':>8s} {'p95_s':>8s}  {'motion':>8s} "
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
    def med(s, key):
        ok = [x[key] for x in by[s] if x["success"]]
        return float(np.median(ok)) if ok else float("nan")

    rate = lambda s: np.mean([x["success"] for x in by[s]])  # noqa: E731
    for base in ("geometric", "heuristic"):
        if "learned" in by and base in by:
            print(f"learned vs {base}: success {rate('learned') / max(rate(base), 1e-9):.2f}x, "
                  f"plan time {med('learned', 'plan_time_s') / med(base, 'plan_time_s'):.2f}x, "
                  f"motion calls {med('learned', 'motion_calls') / med(base, 'motion_calls'):.2f}x, "
                  f"IK calls {med('learned', 'ik_calls') / med(base, 'ik_calls'):.2f}x")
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
    print("\nwhere the motion calls go (mean per world: the plan's options / feasible options explored off the "
          "plan / proposals that failed verification):")
    for s in samplers:
        r = by[s]
        print(f"  {s:18s} " + " / ".join(f"{np.mean([x[k] for x in r]):5.1f}"
                                         for k in ("motion_plan", "motion_explored", "motion_failed")))
    for s in samplers:
        refusals = sorted({x["reason"] for x in rows if x["sampler"] == s and x["refused"]})
        for reason in refusals:
            n = sum(x["reason"] == reason for x in rows if x["sampler"] == s)
            print(f"  {s} refused {n} world(s): {reason}")
    fails = [x for x in rows if not x["success"] and not x["refused"]]
    for x in fails[:15]:
        print(f"  failed: {x['sampler']} seed {x['seed']}: {x['reason']}")
    return 0


if __name__ == "__main__":
    from tamp.cli import run_main

    run_main(main)
