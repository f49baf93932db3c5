"""Datagen throughput: trials/s with 1 and 2 local workers and with local Ray, bytes per frame,
peak memory per worker, and the time a 7,500-trial set would take.

Run: python benchmarks/datagen.py [--trials 60] [--problem problems/stack_obstacle.yaml] [--no-ray]
"""
from __future__ import annotations

import argparse
import resource
import shutil
import tempfile
import time
from pathlib import Path

from tamp.datagen import generate
from tamp.datagen.run import make_shard


def _peak_job(problem: str, trials: int, q) -> None:
    """Worker body: one shard of `trials` trials, then report this process's peak RSS (MB)."""
    from dataclasses import asdict

    from tamp.domains.stack.expert import ExpertConfig, vocabulary_for
    from tamp.problem import load_problem

    out = Path(tempfile.mkdtemp())
    p = load_problem(problem)
    make_shard({"problem": problem, "index": 0, "lo": 0, "hi": trials, "seed": 0, "out": str(out),
                "vocab": list(vocabulary_for(p)), "blocks": list(p.block_names), "expert": asdict(ExpertConfig())})
    q.put(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
    shutil.rmtree(out)


def peak_of_one_worker(problem: str, trials: int) -> float:
    """Peak RSS (MB) of a fresh process that runs one shard of `trials` trials."""
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    q = ctx.Queue()
    proc = ctx.Process(target=_peak_job, args=(problem, trials, q))
    proc.start()
    peak = q.get()
    proc.join()
    return peak


def timed_run(problem: str, trials: int, **kw) -> tuple[float, dict]:
    out = Path(tempfile.mkdtemp())
    try:
        t = time.perf_counter()
        m = generate(problem, out / "ds", trials, seed=123, shard_size=5, progress=False, **kw)
        return time.perf_counter() - t, m
    finally:
        shutil.rmtree(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="problems/stack_obstacle.yaml")
    ap.add_argument("--trials", type=int, default=60)
    ap.add_argument("--no-ray", action="store_true")
    args = ap.parse_args()
    rows = []
    for label, kw in [("process pool, 1 worker", {"workers": 1}), ("process pool, 2 workers", {"workers": 2})] + (
            [] if args.no_ray else [("local Ray, 2 CPUs", {"ray_address": None})]):
        if "ray_address" in kw:
            try:
                import ray
                ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
            except ImportError:
                print("ray not installed: pip install -e '.[ray]'")
                continue
        secs, m = timed_run(args.problem, args.trials, **kw)
        c = m["counts"]
        size = sum(e["bytes"] for e in m["shards"])
        rows.append((label, args.trials / secs, c["successes"] / c["trials"], size / c["frames"]))
    peak = peak_of_one_worker(args.problem, 10)
    print(f"\n{args.problem}, {args.trials} trials per backend (includes worker start-up)")
    print(f"{'backend':28s} {'trials/s':>9s} {'success':>8s} {'bytes/frame':>12s} {'7,500 trials':>13s}")
    base = rows[0][1]
    for label, rate, succ, bpf in rows:
        print(f"{label:28s} {rate:9.2f} {succ:8.1%} {bpf:12.0f} {7500 / rate / 60:10.1f} min   x{rate / base:.2f}")
    print(f"peak RSS of one worker process (10 trials): {peak:.0f} MB (target <= 1536 MB)")


if __name__ == "__main__":
    main()
