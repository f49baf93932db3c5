"""Training throughput of the goal predictor, and the memory of streaming a dataset once.

Run: python benchmarks/train.py --data DIR [--presets fast tiny paper] [--batch-size 32] [--steps 30]
         [--warmup 5] [--threads T] [--device auto] [--no-stream]

1. Streams the whole dataset once (FrameStream(split="all"), the training reader) and prints the peak
   RSS of the process (resource.getrusage) next to what holding every image in memory would take:
   the peak grows by a few shards' worth, not by the dataset.
2. Per preset: Adam steps on the MHP loss over streamed training batches, exactly as learned.train
   does them (prefetch thread, to_device, forward, loss, backward, step); prints the median over the
   timed steps after warm-up as steps/s and samples/s, and the overall rate including data stalls.
"""
from __future__ import annotations

import argparse
import resource
import time

import numpy as np
import torch

from learned.config import get_config
from learned.data import FrameStream, model_targets
from learned.loss import mhp_loss
from learned.model import GoalPredictor, count_parameters
from learned.train_config import resolve_device
from learned.train_data import TrainBatches, open_data, to_device


def rss_mb() -> float:
    """Current resident set size (MB), from /proc (Linux)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KB on Linux


def stream_once(ds, batch_size: int) -> None:
    m = ds.manifest
    n_obs = sum(e.get("n_observations", 0) for e in m["shards"])
    n_frames = sum(e.get("n_frames", 0) for e in m["shards"])
    on_disk = sum(e.get("bytes", 0) for e in m["shards"]) / 2**20
    whole = n_obs * 64 * 64 * 3 / 2**20
    as_samples = n_frames * 2 * 64 * 64 * 3 * 4 / 2**20  # input + goal image, float32, as the model sees them
    before_cur, before_peak = rss_mb(), peak_rss_mb()
    t = time.perf_counter()
    frames = batches = 0
    for b in FrameStream(ds, split="all", batch_size=batch_size, shuffle=True, seed=0, epochs=1):
        frames += b["image"].shape[0]
        batches += 1
    dt = time.perf_counter() - t
    after_peak = peak_rss_mb()
    print(f"dataset {ds.root}: {len(ds.shards)} shards, {n_frames} frames, {n_obs} observations, "
          f"{on_disk:.1f} MB on disk")
    print(f"  streamed once (split=all, shuffle, 8-shard buffer): {frames} frames in {batches} batches, "
          f"{dt:.1f} s ({frames / dt:.0f} frames/s)")
    print(f"  RSS before {before_cur:.0f} MB (peak so far {before_peak:.0f} MB); peak while streaming "
          f"{after_peak:.0f} MB (+{after_peak - before_peak:.0f} MB)")
    print(f"  for comparison: all images as uint8 {whole:.0f} MB; all samples as float32 tensors {as_samples:.0f} MB")


def bench_preset(ds, preset: str, batch_size: int, steps: int, warmup: int, dev: torch.device) -> None:
    cfg = get_config(preset, num_labels=len(ds.vocabulary))
    torch.manual_seed(0)
    model = GoalPredictor(cfg).to(dev).train()
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    batches = TrainBatches(ds, batch_size, 0.1, 0, 8, pin=dev.type == "cuda")
    times, compute = [], []
    try:
        t_all = None
        for i in range(warmup + steps):
            if i == warmup:
                t_all = time.perf_counter()
            t0 = time.perf_counter()
            b = to_device(next(batches), dev)
            t1 = time.perf_counter()
            out = model(b["image"], b["ee"], b["gripper"], b["prev_label"], b["action"])
            loss, _ = mhp_loss(out, model_targets(b), cfg)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            if dev.type == "cuda":
                torch.cuda.synchronize()
            t2 = time.perf_counter()
            if i >= warmup:
                times.append(t2 - t0)
                compute.append(t2 - t1)
        total = time.perf_counter() - t_all
    finally:
        batches.close()
    med = float(np.median(times))
    print(f"{preset:6s} {count_parameters(model):9d} {1 / med:8.2f} {batch_size / med:10.1f} "
          f"{steps / total:9.2f} {batch_size * steps / total:11.1f} {np.median(compute) * 1e3:9.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="dataset directory")
    ap.add_argument("--presets", nargs="+", default=["fast"])
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--steps", type=int, default=30, help="timed steps per preset")
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--device", default="auto")
    ap.add_argument("--no-stream", action="store_true", help="skip the streaming-memory measurement")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    ds = open_data(args.data)
    dev = resolve_device(args.device)
    if not args.no_stream:
        stream_once(ds, args.batch_size)
    print(f"training at batch {args.batch_size} on {dev} ({torch.get_num_threads()} threads), "
          f"{args.warmup} warm-up + {args.steps} timed steps")
    print(f"{'preset':6s} {'params':>9s} {'steps/s':>8s} {'samples/s':>10s} {'overall':>9s} {'samples/s':>11s} "
          f"{'compute':>9s}")
    print(f"{'':6s} {'':>9s} {'(median)':>8s} {'(median)':>10s} {'steps/s':>9s} {'(overall)':>11s} {'ms/step':>9s}")
    for p in args.presets:
        bench_preset(ds, p, args.batch_size, args.steps, args.warmup, dev)
    print(f"peak RSS of the process: {peak_rss_mb():.0f} MB")


if __name__ == "__main__":
    main()
