"""Stream demonstration frames from the HDF5 shards as training samples (one shard in memory).

A sample is one sub-action: the observation at its start (image, encoded ee pose, gripper,
previous label), its label (the action whose goal the network imagines), and the targets:
the observation at its end, the following label, the trial's success. Held-out trials are
chosen by trial seed, never by frame, so no trial is split between train and test.
"""
from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np
import torch
from torch.utils.data import IterableDataset, get_worker_info

from tamp.datagen.store import Dataset, open_dataset

from .pose import GRIPPER_MAX, encode_ee


def is_heldout(trial_seed: int, fraction: float) -> bool:
    """Whether a trial belongs to the held-out split (a fixed function of its seed)."""
    return (int(trial_seed) * 2654435761 % 2**32) / 2**32 < fraction


def load_shard(path: Path, split: str, holdout: float) -> dict[str, np.ndarray]:
    """All frames of one shard in `split` ("train", "test" or "all") as arrays."""
    with h5py.File(path, "r") as f:
        seeds = f["trials/seed"][:]
        fr = {k: f[f"frames/{k}"][:] for k in ("trial", "step", "label", "prev_label", "start", "goal", "success")}
        keep = np.ones(len(fr["trial"]), bool)
        if split != "all":
            held = np.array([is_heldout(s, holdout) for s in seeds])[fr["trial"]]
            keep = held if split == "test" else ~held
        # next label: the label of the following frame of the same trial, else "none" (0)
        nxt = np.zeros_like(fr["label"])
        same = (fr["trial"][1:] == fr["trial"][:-1]) & (fr["step"][1:] == fr["step"][:-1] + 1)
        nxt[:-1][same] = fr["label"][1:][same]
        idx = np.nonzero(keep)[0]
        images = f["obs/image"][:]
        ee = f["obs/ee_pose"][:].astype(float)
        grip = f["obs/gripper"][:]
    enc = np.stack([encode_ee(e) for e in ee]) if len(ee) else np.zeros((0, 6), np.float32)
    s, g = fr["start"][idx], fr["goal"][idx]
    return {
        "image": images[s], "ee": enc[s], "gripper": grip[s, None] / GRIPPER_MAX,
        "prev_label": fr["prev_label"][idx].astype(np.int64), "action": fr["label"][idx].astype(np.int64),
        "goal_image": images[g], "goal_arm": enc[g], "goal_gripper": grip[g, None] / GRIPPER_MAX,
        "next_label": nxt[idx].astype(np.int64), "success": fr["success"][idx].astype(np.float32),
        "trial_seed": seeds[fr["trial"][idx]].astype(np.int64),
    }


def to_tensors(batch: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    """Numpy sample arrays -> model-ready tensors (images as float CHW in [0, 1])."""
    out = {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in batch.items()}
    for k in ("image", "goal_image"):
        out[k] = out[k].permute(0, 3, 1, 2).float().div_(255.0)
    for k in ("ee", "gripper", "goal_arm", "goal_gripper", "success"):
        out[k] = out[k].float()
    return out


class FrameStream(IterableDataset):
    """Batches of frames streamed shard by shard, shuffled within a buffer of a few shards."""

    def __init__(self, root: str | os.PathLike | Dataset, split: str = "train", batch_size: int = 32,
                 holdout: float = 0.1, shuffle: bool = True, seed: int = 0, buffer_shards: int = 8,
                 epochs: int | None = None) -> None:
        self.ds = root if isinstance(root, Dataset) else open_dataset(root)
        self.split, self.batch_size, self.holdout = split, batch_size, holdout
        self.shuffle, self.seed, self.buffer_shards, self.epochs = shuffle, seed, buffer_shards, epochs

    def __iter__(self):
        info = get_worker_info()
        wid, nw = (info.id, info.num_workers) if info else (0, 1)
        epoch = 0
        while self.epochs is None or epoch < self.epochs:
            rng = np.random.default_rng([self.seed, epoch, wid])
            shards = list(self.ds.shards)[wid::nw]
            if self.shuffle:
                rng.shuffle(shards)
            for i in range(0, len(shards), self.buffer_shards):
                parts = [load_shard(p, self.split, self.holdout) for p in shards[i:i + self.buffer_shards]]
                buf = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
                n = len(buf["action"])
                order = rng.permutation(n) if self.shuffle else np.arange(n)
                for j in range(0, n, self.batch_size):
                    sel = order[j:j + self.batch_size]
                    if len(sel) == self.batch_size or not self.shuffle:
                        yield to_tensors({k: v[sel] for k, v in buf.items()})
            epoch += 1


def model_targets(batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The loss's target dict (learned.loss.mhp_loss) from a batch."""
    return {"image": batch["goal_image"], "arm": batch["goal_arm"], "gripper": batch["goal_gripper"],
            "label": batch["next_label"], "success": batch["success"], "action_label": batch["action"]}
