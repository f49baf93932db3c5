"""One command from committed code to shipped weights: a recipe's datasets (tamp.datagen), its training run
(learned.train) and the ONNX export (learned.export), each resumed where an earlier call stopped.

  python -m learned.build RECIPE [--data-root data] [--runs runs] [--workers N] [--threads T] [--dry-run]

RECIPE is a shipped name (learned/recipes/NAME.yaml) or a path; its `data` list names the datasets (problem
file, trials, seed, expert settings) and the rest is the training command's settings. Each stage runs as its
own process (the same commands the model cards give, printed before they run), so a run cut anywhere goes on
from its last shard or checkpoint when the same command is given again. Prints each stage's wall time.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from tamp.cli import EXIT_FAILED, UserError, run_main

from .recipes import load_recipe, load_recipe_data, recipe_path

# Rates measured on this project's 2-core CPU machine (2026-12-25; stack_broad's datagen, stack_broad's fine-tune):
# an estimate for --dry-run, not a promise (a problem's trials differ in length, and other jobs slow both).
TRIALS_PER_S_PER_WORKER = 1.7
STEP_S_BY_THREADS = {1: 1.9, 2: 1.4}  # seconds per training step of batch 32


def estimate_minutes(recipe: str, workers: int | None, threads: int | None) -> list[float]:
    """Each stage's rough wall time in minutes (datagen per dataset, training, export), from the measured rates."""
    import os

    w = workers or os.cpu_count() or 1
    minutes = [d["trials"] / (TRIALS_PER_S_PER_WORKER * w) / 60 for d in load_recipe_data(recipe)]
    steps = int(load_recipe(recipe).get("steps") or 0)
    minutes.append(steps * STEP_S_BY_THREADS.get(min(threads or 2, 2), 1.4) / 60)
    minutes.append(0.5)
    return minutes


def stage_commands(recipe: str, data_root: Path, runs: Path, workers: int | None, threads: int | None) -> list[list[str]]:
    """The commands of a build, in order: one datagen per dataset, then training, then export."""
    datasets = load_recipe_data(recipe)
    if not datasets:
        raise UserError(f"{recipe_path(recipe)}: data: the recipe names no datasets to build from")
    py = [sys.executable, "-m"]
    cmds = []
    for d in datasets:
        cmd = py + ["tamp.datagen", d["problem"], "--trials", str(d["trials"]), "--out", str(data_root / d["out"]),
                    "--seed", str(d["seed"])]
        cmd += ["--workers", str(workers)] if workers else []
        for e in d["expert"]:
            cmd += ["--expert", e]
        cmds.append(cmd)
    run_dir = runs / Path(recipe).stem
    train = py + ["learned.train", *(str(data_root / d["out"]) for d in datasets), "--out", str(run_dir),
                  "--recipe", recipe]
    train += ["--threads", str(threads)] if threads else []
    cmds.append(train)
    cmds.append(py + ["learned.export", str(run_dir / "model.pt")])
    return cmds


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m learned.build", description=__doc__.splitlines()[0])
    ap.add_argument("recipe", help="a shipped recipe name (learned/recipes/NAME.yaml) or a recipe file")
    ap.add_argument("--data-root", type=Path, default=Path("data"), help="where the datasets go (default data/)")
    ap.add_argument("--runs", type=Path, default=Path("runs"), help="where the run directory goes (default runs/)")
    ap.add_argument("--workers", type=int, default=None, help="datagen worker processes (default: one per core)")
    ap.add_argument("--threads", type=int, default=None, help="training threads (default: torch's)")
    ap.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    args = ap.parse_args(argv)
    cmds = stage_commands(args.recipe, args.data_root, args.runs, args.workers, args.threads)
    estimates = estimate_minutes(args.recipe, args.workers, args.threads) if args.dry_run else []
    for i, cmd in enumerate(cmds):
        shown = " ".join(["python", *cmd[1:]])
        print(f"$ {shown}", flush=True)
        if args.dry_run:
            print(f"  (about {estimates[i]:.0f} min on a 2-core CPU; a stage resumes where it stopped)")
            continue
        t0 = time.perf_counter()
        rc = subprocess.call(cmd)
        print(f"  ({time.perf_counter() - t0:.0f} s, exit {rc})", flush=True)
        if rc != 0:
            print(f"error: stage failed (exit {rc}): {shown}; run the same build again to resume", file=sys.stderr)
            return EXIT_FAILED if rc == 1 else rc
    if args.dry_run:
        print(f"total: about {sum(estimates) / 60:.1f} h (rates measured on 2026-12-25: "
              f"{TRIALS_PER_S_PER_WORKER} trials/s per datagen worker, {STEP_S_BY_THREADS[2]} s per training step)")
    return 0


if __name__ == "__main__":
    run_main(main)
