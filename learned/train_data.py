"""The data side of training: a dataset opened with one-line errors, its content fingerprint, the
resumable stream of training batches and the fixed held-out batches of the periodic test loss.

Shared by learned.train, learned.evaluate, learned.ablate and benchmarks/train.py.
"""
from __future__ import annotations

import hashlib
import json
import os
import queue
import threading
from typing import Mapping, Sequence

import numpy as np
import torch

from tamp.errors import UserError
from tamp.datagen.store import Dataset, DatasetError, open_dataset

from .data import FrameStream
from .prompted_data import prompted

__all__ = ["open_data", "open_training_data", "dataset_fingerprint", "epoch_seed", "to_device", "TrainBatches", "heldout_batches"]


def open_data(data_dir: str | os.PathLike | Dataset) -> Dataset:
    """open_dataset with its errors as UserError (one line on the command line)."""
    if isinstance(data_dir, Dataset):
        return data_dir
    try:
        return open_dataset(data_dir)
    except DatasetError as err:
        raise UserError(str(err)) from None


def open_training_data(data_dir: str | os.PathLike | Dataset | Sequence) -> Dataset:
    """One dataset (a path or Dataset) as it is, or a list of them as one PromptedDataset (UserError naming
    what does not fit)."""
    if isinstance(data_dir, (list, tuple)):
        try:
            return prompted([open_data(d) for d in data_dir])
        except ValueError as err:
            raise UserError(str(err)) from None
    return open_data(data_dir)


def dataset_fingerprint(ds: Dataset) -> str:
    """sha256 of the dataset's content identity: its label vocabulary and each shard's file and sha256."""
    ident = {"vocabulary": list(ds.vocabulary),
             "shards": sorted((e["file"], e["sha256"]) for e in ds.manifest.get("shards", []))}
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()


def epoch_seed(seed: int, epoch: int) -> int:
    """The shuffle seed of one pass over the data, derived from the run's seed."""
    return int(np.random.SeedSequence([int(seed), int(epoch)]).generate_state(1)[0])


def to_device(batch: Mapping[str, torch.Tensor], device: torch.device) -> dict[str, torch.Tensor]:
    """The batch's tensors on `device` (non-blocking copies to CUDA, from pinned memory when pinned)."""
    nb = device.type == "cuda"
    return {k: v.to(device, non_blocking=nb) for k, v in batch.items()}


class TrainBatches:
    """Endless training batches with a resumable position (epoch, batch within epoch).

    Epoch e is one pass of ``FrameStream(split="train", seed=hash(seed, e), epochs=1)``. Starting at
    (epoch, skip) replays epoch `epoch`'s stream and drops its first `skip` batches, so a resumed run
    sees the batches an uninterrupted one would. A background thread reads ahead (order kept).
    """

    def __init__(self, ds: Dataset, batch_size: int, holdout: float, seed: int, buffer_shards: int,
                 epoch: int = 0, skip: int = 0, prefetch: int = 4, pin: bool = False) -> None:
        self.ds, self.batch_size, self.holdout, self.seed = ds, batch_size, holdout, seed
        self.buffer_shards, self.pin = buffer_shards, pin
        self.epoch, self.index = epoch, skip          # position of the next batch handed out
        self._q: queue.Queue = queue.Queue(maxsize=max(1, prefetch))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._produce, args=(epoch, skip), daemon=True)
        self._thread.start()

    def _produce(self, epoch: int, skip: int) -> None:
        try:
            while not self._stop.is_set():
                stream = FrameStream(self.ds, split="train", batch_size=self.batch_size, holdout=self.holdout,
                                     shuffle=True, seed=epoch_seed(self.seed, epoch),
                                     buffer_shards=self.buffer_shards, epochs=1)
                n = 0
                for i, b in enumerate(stream):
                    n += 1
                    if i < skip:
                        continue
                    if self.pin:
                        b = {k: v.pin_memory() for k, v in b.items()}
                    while not self._stop.is_set():
                        try:
                            self._q.put(("batch", epoch, i, b), timeout=0.2)
                            break
                        except queue.Full:
                            pass
                    if self._stop.is_set():
                        return
                if n == 0:
                    raise UserError(f"{self.ds.root}: no full training batch of {self.batch_size} frames "
                                    f"(too few training trials for the batch size / holdout)")
                epoch, skip = epoch + 1, 0
        except BaseException as err:  # noqa: BLE001 - handed to the consumer
            if isinstance(err, OSError):
                err = UserError(f"{self.ds.root}: reading a shard failed ({err})")
            self._q.put(("error", err, None, None))

    def __iter__(self) -> "TrainBatches":
        return self

    def __next__(self) -> dict[str, torch.Tensor]:
        kind, epoch, i, b = self._q.get()
        if kind == "error":
            raise epoch
        self.epoch, self.index = epoch, i + 1
        return b

    def close(self) -> None:
        self._stop.set()
        try:
            while True:
                self._q.get_nowait()
        except queue.Empty:
            pass
        self._thread.join(timeout=5)


def heldout_batches(ds: Dataset, batch_size: int, holdout: float, n: int, seed: int = 0) -> list[dict]:
    """The first n batches of a shuffled pass over the held-out split (a fixed sample for test loss)."""
    if n <= 0:
        return []
    out = []
    stream = FrameStream(ds, split="test", batch_size=batch_size, holdout=holdout, shuffle=True,
                         seed=epoch_seed(seed, 10**6), buffer_shards=8, epochs=1)
    for b in stream:
        out.append(b)
        if len(out) >= n:
            break
    if not out:  # fewer held-out frames than a batch: take them as one partial batch
        for b in FrameStream(ds, split="test", batch_size=batch_size, holdout=holdout, shuffle=False, epochs=1):
            out.append(b)
            break
    return out
