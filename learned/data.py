"""Stream demonstration frames from the HDF5 shards as training samples (one shard in memory).

A sample is one sub-action: the observation at its start (image, encoded ee pose, gripper,
previous label), its label (the action whose goal the network imagines), and the targets:
the observation at its end, the following label, the trial's success. Held-out trials are
chosen by trial seed, never by frame, so no trial is split between train and test. Where the frames'
objects are is learned.views; what a prompted model reads of them, learned.prompted_data.
"""
from __future__ import annotations

import os
import zlib
from pathlib import Path
from typing import Any, Callable

import h5py
import numpy as np
import torch
from torch.utils.data import IterableDataset, get_worker_info

from tamp.datagen.store import Dataset, object_columns, open_dataset
from tamp.types import CameraSpec

from .migrate import recorded_domain
from .pose import encoding_for
from .prompted_data import PromptedDataset, prompted_columns
from .views import (VIEW_SLOTS, column_feet, keep_some, object_names, object_views, reference_index, reference_pixels,
                    reference_yaws, to_pixels)


def is_heldout(trial_seed: int, fraction: float) -> bool:
    """Whether a trial belongs to the held-out split (a fixed function of its seed)."""
    return (int(trial_seed) * 2654435761 % 2**32) / 2**32 < fraction


def dataset_domain(ds: Dataset) -> str:
    """The domain a dataset was generated in (its manifest's "domain"; older ones: learned.migrate)."""
    return recorded_domain(ds.manifest)


def dataset_camera(ds: Dataset) -> CameraSpec | None:
    """The camera the dataset's images were taken with: from the manifest, else from its problem file
    (None when neither is at hand; training then skips the object-location loss)."""
    cam = ds.manifest.get("camera")
    if cam:
        return CameraSpec.from_fields(cam)
    path = Path(ds.manifest.get("problem", ""))
    if not path.is_file():
        return None
    from tamp.problem import load_problem
    return load_problem(path, seed=0).camera


def load_shard(path: Path, split: str, holdout: float, vocab: tuple[str, ...] | None = None,
               camera: CameraSpec | None = None, *, encode: Callable[[np.ndarray], np.ndarray],
               gripper_max: float, prompts: Any = None,
               objects: tuple[str, ...] | None = None, hooks: Any = None) -> dict[str, np.ndarray]:
    """All frames of one shard in `split` ("train", "test" or "all") as arrays; with the vocabulary
    and camera also each frame's reference object's pixel and world position (ref_px, ref_valid,
    ref_xyz; see reference_pixels) and every object as the per-object heads see it (learned.views, by the
    domain's `hooks`, its LearnedHooks: object_views, column_feet). `encode` turns a stored pose vector into the network's and
    `gripper_max` is the opening that encodes as 1 (the dataset domain's, learned.pose.encoding_for).
    With `prompts` (the domain's PromptHooks) and the dataset's `objects`, labels become roles and the
    frames gain what a prompted model reads (`prompted_columns`)."""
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
        poses = f["state/block_poses"][:] if camera is not None and vocab is not None else None
        cols = object_columns(f) if prompts is not None else None
    enc = np.stack([encode(e) for e in ee]) if len(ee) else np.zeros((0, 6), np.float32)
    s, g = fr["start"][idx], fr["goal"][idx]
    extra = {}
    if poses is not None:
        labels = fr["label"][idx].astype(np.int64)
        px, valid, xyz = reference_pixels(poses[s], labels, vocab, camera)
        bpx, byaw, bvalid, bxyz = object_views(poses[s], camera, hooks)
        bpx, byaw, bvalid, bxyz = keep_some(bpx, byaw, bvalid, VIEW_SLOTS,
                                            zlib.crc32("/".join(Path(path).parts[-2:]).encode()), bxyz)
        foot = to_pixels(camera, column_feet(poses[s], reference_index(labels, vocab), hooks))
        extra = {"ref_px": px, "ref_valid": valid, "ref_xyz": xyz, "ref_foot_px": foot.astype(np.float32),
                 "ref_yaw": reference_yaws(poses[s], labels, vocab),
                 "blocks_px": bpx, "blocks_yaw": byaw, "blocks_valid": bvalid, "blocks_xyz": bxyz}
    out = {
        "image": images[s], "ee": enc[s], "gripper": grip[s, None] / gripper_max,
        "prev_label": fr["prev_label"][idx].astype(np.int64), "action": fr["label"][idx].astype(np.int64),
        "goal_image": images[g], "goal_arm": enc[g], "goal_gripper": grip[g, None] / gripper_max,
        "next_label": nxt[idx].astype(np.int64), "success": fr["success"][idx].astype(np.float32),
        "trial_seed": seeds[fr["trial"][idx]].astype(np.int64), **extra,
    }
    if prompts is not None:
        out.update(prompted_columns(prompts, vocab, objects, cols, fr, nxt, idx))
    return out


def to_tensors(batch: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    """Numpy sample arrays -> model-ready tensors (images as float CHW in [0, 1])."""
    out = {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in batch.items()}
    for k in ("image", "goal_image"):
        out[k] = out[k].permute(0, 3, 1, 2).float().div_(255.0)
    for k in ("ee", "gripper", "goal_arm", "goal_gripper", "success", "ref_px", "ref_valid", "ref_xyz", "ref_yaw", "prompt",
              "goal_code", "options_prompt", "options_goal", "prior_valid"):
        if k in out:
            out[k] = out[k].float()
    return out


def interleave(shards: list[Path], group: Callable[[Path], Any]) -> list[Path]:
    """The shards reordered so that each group (e.g. each dataset of a multi-dataset run) is spread evenly
    through the list, keeping each group's own order: a buffer of a few consecutive shards then holds
    every group in proportion, not a run of one."""
    groups: dict[Any, list[Path]] = {}
    for s in shards:
        groups.setdefault(group(s), []).append(s)
    if len(groups) < 2:
        return list(shards)
    keyed = [((i + 0.5) / len(g), k, s) for k, g in enumerate(groups.values()) for i, s in enumerate(g)]
    return [s for _, _, s in sorted(keyed, key=lambda t: t[:2])]


class FrameStream(IterableDataset):
    """Batches of frames streamed shard by shard, shuffled within a buffer of a few shards (a shuffled
    stream drops each buffer's last, partial batch unless drop_last=False). The shards of a multi-dataset
    stream are interleaved by dataset, so every buffer mixes them."""

    def __init__(self, root: str | os.PathLike | Dataset, split: str = "train", batch_size: int = 32,
                 holdout: float = 0.1, shuffle: bool = True, seed: int = 0, buffer_shards: int = 8,
                 epochs: int | None = None, drop_last: bool | None = None) -> None:
        self.ds = root if isinstance(root, Dataset) else open_dataset(root)
        self.split, self.batch_size, self.holdout = split, batch_size, holdout
        self.shuffle, self.seed, self.buffer_shards, self.epochs = shuffle, seed, buffer_shards, epochs
        self.drop_last = shuffle if drop_last is None else drop_last  # shuffled: full batches only (default)
        self.encode, _, self.gripper_max = encoding_for(dataset_domain(self.ds))  # the domain's pose encoding
        from tamp.registry import get_domain

        self.hooks = get_domain(dataset_domain(self.ds)).learned  # what the per-object heads see (learned.views)
        parts = self.ds.parts if isinstance(self.ds, PromptedDataset) else [self.ds]
        self._cameras = {id(p): dataset_camera(p) for p in parts}
        self.camera = self._cameras[id(parts[0])]
        self.prompts = None
        if isinstance(self.ds, PromptedDataset):
            self.prompts = self.hooks.prompt

    def load(self, shard: Path) -> dict[str, np.ndarray]:
        """One shard's frames of this stream's split, read the way its own dataset says."""
        part = self.ds.part_of(shard) if isinstance(self.ds, PromptedDataset) else self.ds
        return load_shard(shard, self.split, self.holdout, part.vocabulary, self._cameras[id(part)],
                          encode=self.encode, gripper_max=self.gripper_max, prompts=self.prompts,
                          objects=tuple(part.manifest.get("objects") or object_names(part.vocabulary)),
                          hooks=self.hooks)

    def __iter__(self):
        info = get_worker_info()
        wid, nw = (info.id, info.num_workers) if info else (0, 1)
        epoch = 0
        while self.epochs is None or epoch < self.epochs:
            rng = np.random.default_rng([self.seed, epoch, wid])
            shards = list(self.ds.shards)[wid::nw]
            if self.shuffle:
                rng.shuffle(shards)
            if isinstance(self.ds, PromptedDataset):
                shards = interleave(shards, lambda s: id(self.ds.part_of(s)))
            for i in range(0, len(shards), self.buffer_shards):
                parts = [self.load(p) for p in shards[i:i + self.buffer_shards]]
                buf = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
                n = len(buf["action"])
                order = rng.permutation(n) if self.shuffle else np.arange(n)
                for j in range(0, n, self.batch_size):
                    sel = order[j:j + self.batch_size]
                    if len(sel) == self.batch_size or not self.drop_last:
                        yield to_tensors({k: v[sel] for k, v in buf.items()})
            epoch += 1


def model_targets(batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The loss's target dict (learned.loss.mhp_loss) from a batch."""
    t = {"image": batch["goal_image"], "arm": batch["goal_arm"], "gripper": batch["goal_gripper"],
         "label": batch["next_label"], "success": batch["success"], "action_label": batch["action"]}
    if "ref_px" in batch:
        t.update(ref_px=batch["ref_px"], ref_valid=batch["ref_valid"], ref_xyz=batch["ref_xyz"])
    if "ref_foot_px" in batch:
        t["ref_foot_px"] = batch["ref_foot_px"]
    if "ref_yaw" in batch:
        t["ref_yaw"] = batch["ref_yaw"]
    if "blocks_yaw" in batch:
        t.update(blocks_yaw=batch["blocks_yaw"], blocks_valid=batch["blocks_valid"])
    if "blocks_xyz" in batch:
        t["blocks_xyz"] = batch["blocks_xyz"]
    t["start_image"] = batch["image"]  # for the changed-pixel image term (cfg.w_image_change)
    if "options_mask" in batch:  # a prompted model: the prior's taken option is candidate 0 where it has candidates
        t.update(action_label=torch.zeros_like(batch["action"]), prior_valid=batch["prior_valid"])
    return t


def model_inputs(batch: dict[str, torch.Tensor]) -> dict[str, Any]:
    """The keyword inputs of GoalPredictor.forward beyond the five positional ones: a prompted model's
    prompts, goal codes and candidate options (empty for a fixed-vocabulary batch), and every object's
    pixel for the yaw head's all-objects term where the batch has them."""
    extra = {"blocks_px": batch["blocks_px"]} if "blocks_px" in batch else {}
    if "prompt" not in batch:
        return extra
    return {"prompt": batch["prompt"], "goal": batch["goal_code"],
            "options": {"label": batch["options_label"], "prompt": batch["options_prompt"],
                        "option_goal": batch["options_goal"], "mask": batch["options_mask"]}, **extra}
