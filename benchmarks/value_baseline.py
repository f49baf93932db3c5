"""How well a trial's success can be told from its progress alone: the yardstick for the value V(h)'s AUC.

Run: python benchmarks/value_baseline.py DATA_DIR [DATA_DIR ...]

For every frame of a demonstration dataset (python -m tamp.datagen), the trial's success is scored by how
many sub-actions its goal still needs (9 per `on` goal: a pick's 4 and a place's 5), nothing of the image or
the poses. Printed per dataset: the trials' success rate, what ended the failed ones (the expert's injected
execution error: a grasp that misses, a release that topples, a contact), and the AUC of that progress-only
score over the frames. The expert's errors are drawn after the frame, so a value can beat this score only by
what the scene shows of the risk ahead (a neighbour beside a block, the obstacle near a path); compare the
learned value's AUC (`python -m learned.calibrate W DATA --dry-run`) with this one, not with 1.
"""
from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

import numpy as np


SUB_ACTIONS_PER_GOAL = 9  # pick: align, grasp, close_gripper, lift; place: align, add, open, align again, done


def goal_count(goal_json: bytes | str) -> int:
    """How many blocks the trial's goal stacks: its `on` facts, or an any_stack height less one."""
    goal = json.loads(goal_json)
    return len(goal.get("on") or []) or max(1, int(goal.get("any_stack") or 2) - 1)


def progress_scores(folder: Path) -> tuple[np.ndarray, np.ndarray, collections.Counter, int]:
    """(score per frame: minus the sub-actions left, success per frame, failure kinds, trials)."""
    import h5py

    from tamp.cli import UserError

    shards = sorted(folder.glob("shard_*.h5"))
    if not shards:
        raise UserError(f"{folder}: no shard_*.h5 files (a dataset folder of python -m tamp.datagen)")
    scores, success, failures, trials = [], [], collections.Counter(), 0
    for shard in shards:
        with h5py.File(shard, "r") as f:
            goals = [goal_count(g) for g in f["trials/goal"][:]]
            trials += len(goals)
            failures.update(k.decode() for k, ok in zip(f["trials/failure"][:], f["trials/success"][:]) if not ok)
            for t, step, ok in zip(f["frames/trial"][:], f["frames/step"][:], f["frames/success"][:]):
                scores.append(int(step) - SUB_ACTIONS_PER_GOAL * goals[int(t)])
                success.append(int(ok))
    return np.array(scores, float), np.array(success), failures, trials


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/value_baseline.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("data", nargs="+", type=Path, metavar="DATA_DIR")
    args = ap.parse_args(argv)
    from learned.metrics import roc_auc

    print("| dataset | trials | succeeded | failures (kind: trials) | frames | progress-only AUC |")
    print("|---|---:|---:|---|---:|---:|")
    for folder in args.data:
        scores, success, failures, trials = progress_scores(folder)
        kinds = ", ".join(f"{k}: {n}" for k, n in failures.most_common())
        rate = 1 - sum(failures.values()) / trials
        print(f"| {folder} | {trials} | {rate:.0%} | {kinds} | {len(scores)} | {roc_auc(scores, success):.3f} |")
    return 0


if __name__ == "__main__":
    from tamp.cli import run_main

    run_main(main)
