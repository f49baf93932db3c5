"""Stream demonstration frames from the HDF5 shards as training samples (one shard in memory).

A sample is one sub-action: the observation at its start (image, encoded ee pose, gripper,
previous label), its label (the action whose goal the network imagines), and the targets:
the observation at its end, the following label, the trial's success. Held-out trials are
chosen by trial seed, never by frame, so no trial is split between train and test.
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Callable

import h5py
import numpy as np
import torch
from torch.utils.data import IterableDataset, get_worker_info

from tamp.datagen.store import Dataset, open_dataset
from tamp.scene import project_to_image
from tamp.types import CameraSpec

from .pose import encoding_for


def is_heldout(trial_seed: int, fraction: float) -> bool:
    """Whether a trial belongs to the held-out split (a fixed function of its seed)."""
    return (int(trial_seed) * 2654435761 % 2**32) / 2**32 < fraction


_REFERENCE = re.compile(r"\((?:[a-z_]+=)?([^)=]+)\)")


def reference_object(label: str) -> str | None:
    """The object a label's goal is defined by: "pick(red):align" -> red, "place(on=blue):..." -> blue."""
    m = _REFERENCE.search(label)
    return m.group(1) if m else None


def object_names(vocab: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """The objects the vocabulary names, in order of first mention (the order of state/block_poses)."""
    names: list[str] = []
    for label in vocab:
        name = reference_object(label)
        if name is not None and name not in names:
            names.append(name)
    return tuple(names)


def dataset_domain(ds: Dataset) -> str:
    """The domain a dataset was generated in (its manifest's "domain"; "stack" for older datasets)."""
    return ds.manifest.get("domain", "stack")


def dataset_camera(ds: Dataset) -> CameraSpec | None:
    """The camera the dataset's images were taken with: from the manifest, else from its problem file
    (None when neither is at hand; training then skips the object-location loss)."""
    cam = ds.manifest.get("camera")
    if cam:
        return CameraSpec(**{k: tuple(v) if isinstance(v, list) else v for k, v in cam.items()})
    path = Path(ds.manifest.get("problem", ""))
    if not path.is_file():
        return None
    from tamp.problem import load_problem
    return load_problem(path, seed=0).camera


def reference_pixels(block_poses: np.ndarray, labels: np.ndarray, vocab: tuple[str, ...],
                     camera: CameraSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where each label's reference object is in its start image, in the soft-argmax's [-1, 1]
    coordinates (pixel centres at -1 + 2 i / (S - 1)), whether it has one and it is in view, and
    where it is in the world (its centre, (N, 3)).

    block_poses (N, n_objects, 4, 4) world poses; labels (N,) indices into vocab.
    """
    names = object_names(vocab)
    ref = np.array([names.index(r) if (r := reference_object(l)) in names else -1 for l in vocab])[labels]
    valid = ref >= 0
    centres = block_poses[np.arange(len(labels)), np.maximum(ref, 0), :3, 3]
    uv = project_to_image(camera, centres) - 0.5 if len(labels) else np.zeros((0, 2))
    size = np.array([camera.width, camera.height], float)
    norm = -1.0 + 2.0 * uv / (size - 1.0)
    valid &= np.all(np.abs(norm) <= 1.0, axis=1)
    return norm.astype(np.float32), valid.astype(np.float32), centres.astype(np.float32)


def load_shard(path: Path, split: str, holdout: float, vocab: tuple[str, ...] | None = None,
               camera: CameraSpec | None = None, *, encode: Callable[[np.ndarray], np.ndarray],
               gripper_max: float) -> dict[str, np.ndarray]:
    """All frames of one shard in `split` ("train", "test" or "all") as arrays; with the vocabulary
    and camera also each frame's reference object's pixel and world position (ref_px, ref_valid,
    ref_xyz; see reference_pixels). `encode` turns a stored pose vector into the network's and
    `gripper_max` is the opening that encodes as 1 (the dataset domain's, learned.pose.encoding_for)."""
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
    enc = np.stack([encode(e) for e in ee]) if len(ee) else np.zeros((0, 6), np.float32)
    s, g = fr["start"][idx], fr["goal"][idx]
    extra = {}
    if poses is not None:
        px, valid, xyz = reference_pixels(poses[s], fr["label"][idx].astype(np.int64), vocab, camera)
        extra = {"ref_px": px, "ref_valid": valid, "ref_xyz": xyz}
    return {
        "image": images[s], "ee": enc[s], "gripper": grip[s, None] / gripper_max,
        "prev_label": fr["prev_label"][idx].astype(np.int64), "action": fr["label"][idx].astype(np.int64),
        "goal_image": images[g], "goal_arm": enc[g], "goal_gripper": grip[g, None] / gripper_max,
        "next_label": nxt[idx].astype(np.int64), "success": fr["success"][idx].astype(np.float32),
        "trial_seed": seeds[fr["trial"][idx]].astype(np.int64), **extra,
    }


def to_tensors(batch: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    """Numpy sample arrays -> model-ready tensors (images as float CHW in [0, 1])."""
    out = {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in batch.items()}
    for k in ("image", "goal_image"):
        out[k] = out[k].permute(0, 3, 1, 2).float().div_(255.0)
    for k in ("ee", "gripper", "goal_arm", "goal_gripper", "success", "ref_px", "ref_valid", "ref_xyz"):
        if k in out:
            out[k] = out[k].float()
    return out


class FrameStream(IterableDataset):
    """Batches of frames streamed shard by shard, shuffled within a buffer of a few shards (a shuffled
    stream drops each buffer's last, partial batch unless drop_last=False)."""

    def __init__(self, root: str | os.PathLike | Dataset, split: str = "train", batch_size: int = 32,
                 holdout: float = 0.1, shuffle: bool = True, seed: int = 0, buffer_shards: int = 8,
                 epochs: int | None = None, drop_last: bool | None = None) -> None:
        self.ds = root if isinstance(root, Dataset) else open_dataset(root)
        self.split, self.batch_size, self.holdout = split, batch_size, holdout
        self.shuffle, self.seed, self.buffer_shards, self.epochs = shuffle, seed, buffer_shards, epochs
        self.drop_last = shuffle if drop_last is None else drop_last  # shuffled: full batches only (default)
        self.camera = dataset_camera(self.ds)
        self.encode, _, self.gripper_max = encoding_for(dataset_domain(self.ds))  # the domain's pose encoding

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
                parts = [load_shard(p, self.split, self.holdout, self.ds.vocabulary, self.camera,
                                    encode=self.encode, gripper_max=self.gripper_max) for p in shards[i:i + self.buffer_shards]]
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
    return t
