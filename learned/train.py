"""Train the goal predictor on a demonstration dataset (streamed shard by shard).

    python -m learned.train DATA_DIR --out RUN_DIR [--config fast] [--steps 20000] [--batch-size 32]
        [--lr 1e-3] [--seed 0] [--holdout 0.1] [--eval-every 500] [--checkpoint-every 500]
        [--threads T] [--device auto|cpu|cuda] [--set key=value ...] [--resume | --overwrite]

Adam on the MHP loss (learned.loss) over batches of FrameStream(split="train"); a fixed handful of
held-out batches (split="test", whole trials never seen in training) gives the periodic test loss.

RUN_DIR gets
  log.csv          step, epoch, time, samples/s, and every loss part (train: mean over the rows'
                   interval; test_*: on the held-out batches, on evaluation rows only)
  checkpoint.pt    model + optimizer + step + data position + RNG states + config + dataset fingerprint
                   and vocabulary, written atomically every --checkpoint-every steps and at the end
  model.pt         weights for inference (learned.model.load_checkpoint), with the label vocabulary
  config.json      the model config, training settings and dataset identity
  tb/              TensorBoard events, when tensorboardX (pip install .[tb]) is importable

A RUN_DIR holding a checkpoint of the same settings is resumed automatically (or --resume): the run
continues at the saved step with the saved optimizer, RNG and data position, so that (on CPU) the
result is bitwise that of an uninterrupted run. --steps is the total, not the number of new steps.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import hashlib
import json
import math
import os
import queue
import sys
import threading
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import torch

from tamp.cli import UserError, run_main
from tamp.datagen.store import Dataset, DatasetError, open_dataset

from tamp.fileio import write_text_atomic

from .config import PRESETS, ModelConfig, get_config
from .data import FrameStream, model_targets
from .frames import fit_frames
from .loss import mhp_loss


def targets(model, b: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The loss targets; with cfg.w_latent > 0 also h_goal, the encoding of the real goal
    observation (whose previous label is the action), so that V(h'_i) of an imagined future is
    the value of a state the encoder knows (as in "Visual Robot Task Planning")."""
    t = model_targets(b)
    if model.cfg.w_latent > 0:
        with torch.no_grad():
            t["h_goal"] = model.encode(b["goal_image"], b["goal_arm"], b["goal_gripper"], b["action"])[0]
    return t
from .model import GoalPredictor, count_parameters, save_checkpoint

__all__ = ["train", "main", "parse_overrides", "dataset_fingerprint", "resolve_device", "build_config",
           "open_data", "PARTS", "CHECKPOINT", "MODEL", "CONFIG", "LOG"]

PARTS = ("total", "mhp", "image", "arm", "gripper", "label", "value", "prior", "locate", "anchor", "confidence")
CHECKPOINT, MODEL, CONFIG, LOG = "checkpoint.pt", "model.pt", "config.json", "log.csv"
CKPT_FORMAT = "learned-train-checkpoint"
CKPT_VERSION = 1
# Settings that change the training trajectory: a checkpoint resumes only when these agree.
TRAJECTORY_KEYS = ("batch_size", "lr", "seed", "holdout", "buffer_shards")
LOG_COLUMNS = (["step", "epoch", "time_s", "samples_per_s"] + [f"train_{p}" for p in PARTS]
               + [f"test_{p}" for p in PARTS])


# ---- small helpers ----------------------------------------------------------------------------------

def open_data(data_dir: str | os.PathLike | Dataset) -> Dataset:
    """open_dataset with its errors as UserError (one line on the command line)."""
    if isinstance(data_dir, Dataset):
        return data_dir
    try:
        return open_dataset(data_dir)
    except DatasetError as err:
        raise UserError(str(err)) from None


def dataset_fingerprint(ds: Dataset) -> str:
    """sha256 of the dataset's content identity: its label vocabulary and each shard's file and sha256."""
    ident = {"vocabulary": list(ds.vocabulary),
             "shards": sorted((e["file"], e["sha256"]) for e in ds.manifest.get("shards", []))}
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()


def resolve_device(device: str = "auto") -> torch.device:
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise UserError(f"--device {device}: CUDA is not available on this machine")
    try:
        return torch.device(device)
    except RuntimeError as err:
        raise UserError(f"--device {device}: {err}") from None


def _parse_value(text: str, kind: str, key: str) -> Any:
    t = text.strip()
    if kind == "bool":
        low = t.lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise UserError(f"--set {key}={text}: expected true/false")
    try:
        if kind == "int":
            return int(t)
        if kind == "float":
            return float(t)
    except ValueError:
        raise UserError(f"--set {key}={text}: expected a{'n' if kind == 'int' else ''} {kind}") from None
    return t


def parse_overrides(items: Sequence[str] | Mapping[str, Any] | None) -> dict[str, Any]:
    """'key=value' strings (or a dict) -> typed ModelConfig overrides; unknown keys are a UserError."""
    if not items:
        return {}
    types = {f.name: (f.type if isinstance(f.type, str) else f.type.__name__)
             for f in dataclasses.fields(ModelConfig)}
    out: dict[str, Any] = {}
    pairs = items.items() if isinstance(items, Mapping) else [
        (s.split("=", 1) if "=" in s else (s, None)) for s in items]
    for key, value in pairs:
        key = key.strip()
        if key not in types:
            raise UserError(f"--set {key}: not a model config field (known: {', '.join(sorted(types))})")
        if value is None:
            raise UserError(f"--set {key}: expected key=value")
        out[key] = _parse_value(value, types[key], key) if isinstance(value, str) else value
    return out


def build_config(config: str | ModelConfig | Mapping[str, Any], num_labels: int,
                 overrides: Mapping[str, Any] | Sequence[str] | None = None) -> ModelConfig:
    """The model config: a preset name / ModelConfig / dict, overridden, num_labels from the dataset."""
    ov = parse_overrides(overrides)
    try:
        if isinstance(config, ModelConfig):
            base = config
        elif isinstance(config, Mapping):
            base = ModelConfig.from_dict(config)
        else:
            if config not in PRESETS:
                raise UserError(f"--config {config}: unknown preset (choose from {', '.join(sorted(PRESETS))})")
            base = get_config(config)
        return base.replace(**ov, num_labels=num_labels)
    except (ValueError, TypeError) as err:
        raise UserError(f"bad model config: {err}") from None


def _atomic_torch_save(obj: Any, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        torch.save(obj, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


_atomic_write_text = write_text_atomic  # used by evaluate and ablate too


def _save_model(model: GoalPredictor, path: Path, **extra: Any) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    save_checkpoint(model, tmp, **extra)
    os.replace(tmp, path)


def _epoch_seed(seed: int, epoch: int) -> int:
    return int(np.random.SeedSequence([int(seed), int(epoch)]).generate_state(1)[0])


def to_device(batch: Mapping[str, torch.Tensor], device: torch.device) -> dict[str, torch.Tensor]:
    nb = device.type == "cuda"
    return {k: v.to(device, non_blocking=nb) for k, v in batch.items()}


# ---- the batch stream -----------------------------------------------------------------------------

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
                                     shuffle=True, seed=_epoch_seed(self.seed, epoch),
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
                         seed=_epoch_seed(seed, 10**6), buffer_shards=8, epochs=1)
    for b in stream:
        out.append(b)
        if len(out) >= n:
            break
    if not out:  # fewer held-out frames than a batch: take them as one partial batch
        for b in FrameStream(ds, split="test", batch_size=batch_size, holdout=holdout, shuffle=False, epochs=1):
            out.append(b)
            break
    return out


@torch.no_grad()
def heldout_loss(model: GoalPredictor, batches: list[dict], device: torch.device, seed: int = 0) -> dict[str, float]:
    """Mean loss parts over the batches in eval mode, with noise from a fixed generator (no global RNG)."""
    if not batches:
        return {}
    was_training = model.training
    model.eval()
    g = torch.Generator().manual_seed(int(seed) + 7919)
    sums = {p: 0.0 for p in PARTS}
    count = 0
    for b in batches:
        b = to_device(b, device)
        bs = b["image"].shape[0]
        noise = None
        if model.cfg.noise_dim:
            noise = torch.rand(bs, model.cfg.noise_dim, generator=g).to(device)
        out = model(b["image"], b["ee"], b["gripper"], b["prev_label"], b["action"], noise=noise)
        total, parts = mhp_loss(out, targets(model, b), model.cfg)
        vals = {"total": total, **{p: parts.get(p, 0.0) for p in PARTS if p != "total"}}
        for p in PARTS:
            sums[p] += float(vals[p]) * bs
        count += bs
    model.train(was_training)
    return {p: sums[p] / count for p in PARTS}


# ---- logging -----------------------------------------------------------------------------------------

class RunLog:
    """log.csv (always) and TensorBoard (when tensorboardX or torch's tensorboard is importable)."""

    def __init__(self, run_dir: Path, start_step: int, tensorboard: bool = True) -> None:
        self.path = run_dir / LOG
        rows: list[dict] = []
        if start_step > 0 and self.path.exists():  # keep the rows up to the checkpoint, drop later ones
            with open(self.path, newline="") as f:
                rows = [r for r in csv.DictReader(f) if r.get("step") and int(r["step"]) <= start_step]
        self._f = open(self.path, "w", newline="")
        self._w = csv.DictWriter(self._f, fieldnames=LOG_COLUMNS, extrasaction="ignore")
        self._w.writeheader()
        for r in rows:
            self._w.writerow(r)
        self._f.flush()
        self.tb = None
        self.tb_error: str | None = None
        if tensorboard:
            self.tb = self._open_tb(run_dir / "tb", start_step)

    def _open_tb(self, path: Path, start_step: int):
        try:
            from tensorboardX import SummaryWriter  # type: ignore[import-not-found]
            return SummaryWriter(str(path), purge_step=start_step if start_step > 0 else None)
        except ImportError:
            pass
        try:
            from torch.utils.tensorboard import SummaryWriter  # type: ignore[import-not-found]
            return SummaryWriter(str(path), purge_step=start_step if start_step > 0 else None)
        except ImportError as err:
            self.tb_error = str(err)
            return None

    def write(self, row: Mapping[str, Any]) -> None:
        self._w.writerow({k: ("" if v is None else (f"{v:.6g}" if isinstance(v, float) else v))
                          for k, v in row.items()})
        self._f.flush()
        if self.tb is not None:
            step = int(row["step"])
            for k, v in row.items():
                if k != "step" and isinstance(v, (int, float)) and v is not None and math.isfinite(v):
                    self.tb.add_scalar(k.replace("train_", "train/").replace("test_", "test/"), v, step)

    def close(self) -> None:
        self._f.close()
        if self.tb is not None:
            self.tb.close()


# ---- training ----------------------------------------------------------------------------------------

def warm_start(model: GoalPredictor, path: str | os.PathLike) -> dict[str, Any]:
    """Copy the weights of the model file at `path` into `model` wherever name and shape agree;
    returns {"from", "copied", "new"} (counts of tensors) for the run's config.json."""
    from .model import load_checkpoint
    try:
        src, _ = load_checkpoint(path)
    except Exception as err:  # noqa: BLE001 - missing, corrupt or foreign file
        raise UserError(f"{path}: --init needs a model file ({type(err).__name__}: {str(err)[:120]})") from None
    theirs, mine = src.state_dict(), model.state_dict()
    same = {k: v for k, v in theirs.items() if k in mine and mine[k].shape == v.shape}
    mine.update(same)
    model.load_state_dict(mine)
    return {"from": str(path), "copied": len(same), "new": len(mine) - len(same),
            "frames_copied": all(k in same for k in ("frame_tool", "frame_object", "frame_bias"))}


def _settings_mismatch(saved: Mapping[str, Any], cfg: ModelConfig, settings: Mapping[str, Any]) -> list[str]:
    diffs = []
    saved_cfg = saved.get("config", {})
    for k, v in cfg.to_dict().items():
        if saved_cfg.get(k) != v:
            diffs.append(f"{k}={saved_cfg.get(k)!r} (asked {v!r})")
    for k in TRAJECTORY_KEYS:
        if saved.get("train", {}).get(k) != settings[k]:
            diffs.append(f"{k}={saved.get('train', {}).get(k)!r} (asked {settings[k]!r})")
    return diffs


def _load_train_checkpoint(path: Path) -> dict:
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - any unreadable file is a user-level error
        raise UserError(f"{path}: unreadable checkpoint ({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}); "
                        "delete it or pass --overwrite") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != CKPT_FORMAT:
        raise UserError(f"{path}: not a training checkpoint of learned.train")
    return ckpt


def train(data_dir: str | os.PathLike | Dataset, out_dir: str | os.PathLike,
          config: str | ModelConfig | Mapping[str, Any] = "fast", steps: int = 1000, *,
          batch_size: int = 32, lr: float = 1e-3, seed: int = 0, holdout: float = 0.1,
          eval_every: int = 500, eval_batches: int = 4, checkpoint_every: int = 500, log_every: int = 10,
          buffer_shards: int = 8, threads: int | None = None, device: str = "auto",
          resume: bool | None = None, overrides: Mapping[str, Any] | Sequence[str] | None = None,
          progress: bool = False, tensorboard: bool = True, prefetch: int = 4,
          grad_clip: float | None = None, init: str | os.PathLike | None = None) -> dict[str, Any]:
    """Train (or resume) a run in out_dir for `steps` total steps; returns a summary dict.

    init: a model file (model.pt) whose weights start a fresh run wherever names and shapes
    match (a warm start, e.g. after adding a head; its fitted frames are kept); ignored when resuming.

    resume: None = resume when out_dir has a checkpoint of the same settings (refuse when it differs),
    True = require a checkpoint, False = start afresh (overwriting out_dir's run files).
    Raises UserError for bad input (dataset, vocabulary, settings, checkpoint).
    Returns: run_dir, step, start_step, resumed, device, parameters, time_s (this call), samples_per_s
    (training only), train (loss parts averaged over the last log interval), test (last held-out loss
    parts, {} without held-out data), vocabulary, dataset_fingerprint, config (dict), paths.
    """
    if steps < 0 or batch_size < 1 or lr <= 0 or not 0.0 <= holdout < 1.0:
        raise UserError("need steps >= 0, batch size >= 1, lr > 0 and 0 <= holdout < 1")
    eval_every, checkpoint_every, log_every = max(1, eval_every), max(1, checkpoint_every), max(1, log_every)
    ds = open_data(data_dir)
    vocab = list(ds.vocabulary)
    fingerprint = dataset_fingerprint(ds)
    cfg = build_config(config, len(vocab), overrides)
    preset = config if isinstance(config, str) else None
    run_dir = Path(out_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    dev = resolve_device(device)
    if threads:
        torch.set_num_threads(int(threads))
    settings = {"batch_size": int(batch_size), "lr": float(lr), "seed": int(seed), "holdout": float(holdout),
                "buffer_shards": int(buffer_shards), "steps": int(steps), "eval_every": eval_every,
                "eval_batches": int(eval_batches), "checkpoint_every": checkpoint_every, "log_every": log_every,
                "grad_clip": grad_clip, "optimizer": "adam"}

    # ---- resume or fresh ----
    ckpt_path = run_dir / CHECKPOINT
    ckpt = None
    if resume is True and not ckpt_path.exists():
        raise UserError(f"{ckpt_path}: no checkpoint to resume")
    if resume is not False and ckpt_path.exists():
        ckpt = _load_train_checkpoint(ckpt_path)
        saved_vocab = list(ckpt.get("dataset", {}).get("vocabulary", []))
        if saved_vocab != vocab:
            raise UserError(f"{ds.root}: label vocabulary ({len(vocab)} labels) differs from the run's in "
                            f"{run_dir} ({len(saved_vocab)} labels); use the run's dataset or another --out")
        diffs = _settings_mismatch(ckpt, cfg, settings)
        if diffs:
            raise UserError(f"{run_dir}: holds a run with other settings ({'; '.join(diffs[:4])}); "
                            "choose another --out or pass --overwrite")
        if ckpt.get("dataset", {}).get("fingerprint") != fingerprint:
            print(f"warning: {ds.root}: dataset content differs from the one {run_dir} was trained on "
                  "(same vocabulary); resuming anyway", file=sys.stderr)

    torch.manual_seed(seed)
    model = GoalPredictor(cfg).to(dev)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    start_step, epoch, skip, elapsed0 = 0, 0, 0, 0.0
    if ckpt is not None:
        try:
            model.load_state_dict(ckpt["model"])
            opt.load_state_dict(ckpt["optimizer"])
        except (KeyError, RuntimeError, ValueError) as err:
            raise UserError(f"{ckpt_path}: checkpoint does not fit the model ({str(err).splitlines()[0]})") from None
        start_step, epoch, skip = int(ckpt["step"]), int(ckpt["epoch"]), int(ckpt["batch_in_epoch"])
        elapsed0 = float(ckpt.get("elapsed_s", 0.0))
        torch.set_rng_state(ckpt["rng"]["torch"])
        if dev.type == "cuda" and ckpt["rng"].get("cuda"):
            try:
                torch.cuda.set_rng_state_all(ckpt["rng"]["cuda"])
            except (RuntimeError, IndexError):
                pass
    warm = frames = None
    if init is not None and ckpt is None:
        warm = warm_start(model, init)
    if cfg.frame_fit and ckpt is None and not (warm and warm.get("frames_copied")):
        stream = FrameStream(ds, split="train", batch_size=512, holdout=holdout, shuffle=True,
                             seed=_epoch_seed(seed, 10**6 + 1), buffer_shards=buffer_shards, epochs=1)
        if stream.camera is None:
            raise UserError(f"{ds.root}: frame_fit needs the dataset's camera (in its manifest, or its problem file "
                            f"{ds.manifest.get('problem')!r}) to find each frame's object; pass --set frame_fit=false")
        frames = fit_frames(model, stream)
    model.train()

    dataset_info = {"root": str(ds.root), "fingerprint": fingerprint, "vocabulary": vocab,
                    "n_shards": len(ds.shards), "trials": ds.manifest.get("counts", {}).get("trials")}
    _atomic_write_text(run_dir / CONFIG, json.dumps(
        {"preset": preset, "model": cfg.to_dict(), "train": settings, "dataset": dataset_info, "init": warm, "frames": frames,
         "device": str(dev), "torch": torch.__version__, "parameters": count_parameters(model)}, indent=1) + "\n")

    def save_all(step: int, data_epoch: int, data_index: int, elapsed: float) -> None:
        rng = {"torch": torch.get_rng_state()}
        if dev.type == "cuda":
            rng["cuda"] = torch.cuda.get_rng_state_all()
        _atomic_torch_save({"format": CKPT_FORMAT, "version": CKPT_VERSION, "step": step, "epoch": data_epoch,
                            "batch_in_epoch": data_index, "elapsed_s": elapsed, "model": model.state_dict(),
                            "optimizer": opt.state_dict(), "rng": rng, "config": cfg.to_dict(),
                            "preset": preset, "train": settings, "dataset": dataset_info}, ckpt_path)
        _save_model(model, run_dir / MODEL, vocabulary=vocab, step=step, holdout=float(holdout),
                    seed=int(seed), dataset_fingerprint=fingerprint, preset=preset)

    test_batches = heldout_batches(ds, batch_size, holdout, eval_batches, seed)
    if eval_batches > 0 and not test_batches:
        print(f"warning: {ds.root}: no held-out frames at holdout {holdout}; no test loss is logged",
              file=sys.stderr)
    log = RunLog(run_dir, start_step, tensorboard=tensorboard)
    batches = TrainBatches(ds, batch_size, holdout, seed, buffer_shards, epoch, skip,
                           prefetch=prefetch, pin=dev.type == "cuda") if steps > start_step else None
    from tqdm import tqdm
    bar = tqdm(total=steps, initial=start_step, desc="train", unit="step", disable=not progress,
               dynamic_ncols=True, file=sys.stderr)

    t_call = time.perf_counter()
    train_time = 0.0           # seconds spent in training steps (no eval / checkpoint)
    trained_samples = 0
    acc = torch.zeros(len(PARTS), device=dev)
    zero = torch.zeros((), device=dev)  # a part this model/dataset has not (e.g. locate)
    acc_n, interval_samples, interval_time = 0, 0, 0.0
    last_train: dict[str, float] = {}
    last_test: dict[str, float] = {}
    step = start_step
    try:
        while step < steps:
            t0 = time.perf_counter()
            b = to_device(next(batches), dev)
            out = model(b["image"], b["ee"], b["gripper"], b["prev_label"], b["action"])
            loss, parts = mhp_loss(out, targets(model, b), cfg)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            if grad_clip:
                torch.nn.utils.clip_grad_norm_(model.parameters(), grad_clip)
            opt.step()
            acc += torch.stack([loss.detach()] + [parts.get(p, zero) for p in PARTS[1:]])
            acc_n += 1
            step += 1
            bs = b["image"].shape[0]
            interval_samples += bs
            trained_samples += bs
            if dev.type == "cuda" and (step % log_every == 0 or step == steps):
                torch.cuda.synchronize()
            dt = time.perf_counter() - t0
            interval_time += dt
            train_time += dt
            bar.update(1)
            is_eval = step % eval_every == 0 or step == steps
            if step % log_every == 0 or is_eval:
                means = (acc / acc_n).tolist()
                last_train = dict(zip(PARTS, means))
                if not all(math.isfinite(v) for v in means):
                    raise RuntimeError(f"loss became non-finite at step {step}: {last_train}")
                row: dict[str, Any] = {"step": step, "epoch": batches.epoch,
                                       "time_s": elapsed0 + time.perf_counter() - t_call,
                                       "samples_per_s": interval_samples / max(interval_time, 1e-9),
                                       **{f"train_{p}": v for p, v in last_train.items()}}
                if is_eval and test_batches:
                    last_test = heldout_loss(model, test_batches, dev, seed)
                    row.update({f"test_{p}": v for p, v in last_test.items()})
                log.write(row)
                post = {"loss": f"{last_train['total']:.4f}", "img": f"{last_train['image']:.4f}",
                        "arm": f"{last_train['arm']:.4f}", "val": f"{last_train['value']:.3f}"}
                if last_test:
                    post["test"] = f"{last_test['total']:.4f}"
                bar.set_postfix(post, refresh=False)
                acc.zero_()
                acc_n, interval_samples, interval_time = 0, 0, 0.0
            if step % checkpoint_every == 0 and step < steps:
                save_all(step, batches.epoch, batches.index, elapsed0 + time.perf_counter() - t_call)
    finally:
        bar.close()
        if batches is not None:
            batches.close()
        log.close()
    data_epoch, data_index = (batches.epoch, batches.index) if batches is not None else (epoch, skip)
    elapsed = elapsed0 + time.perf_counter() - t_call
    if steps > start_step or not (run_dir / MODEL).exists() or ckpt is None:
        save_all(step, data_epoch, data_index, elapsed)
    if not last_test and test_batches:
        last_test = heldout_loss(model, test_batches, dev, seed)
    return {"run_dir": str(run_dir), "step": step, "start_step": start_step, "resumed": ckpt is not None,
            "device": str(dev), "parameters": count_parameters(model), "time_s": time.perf_counter() - t_call,
            "samples_per_s": trained_samples / train_time if train_time > 0 else float("nan"),
            "train": last_train, "test": last_test, "vocabulary": vocab, "dataset_fingerprint": fingerprint,
            "config": cfg.to_dict(), "tensorboard": log.tb is not None,
            "paths": {k: str(run_dir / v) for k, v in
                      (("checkpoint", CHECKPOINT), ("model", MODEL), ("config", CONFIG), ("log", LOG))}}


# ---- command line -----------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m learned.train", description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.splitlines()[6:]))
    ap.add_argument("data_dir", help="dataset directory (python -m tamp.datagen)")
    ap.add_argument("--out", required=True, help="run directory (created; resumed when it holds a checkpoint)")
    ap.add_argument("--config", default="fast", help=f"model preset: {', '.join(sorted(PRESETS))} (default fast)")
    ap.add_argument("--steps", type=int, default=20000, help="total training steps (default 20000)")
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--holdout", type=float, default=0.1, help="share of trials held out for testing (by seed)")
    ap.add_argument("--eval-every", type=int, default=500, help="held-out loss every N steps")
    ap.add_argument("--eval-batches", type=int, default=4, help="held-out batches per evaluation")
    ap.add_argument("--checkpoint-every", type=int, default=500)
    ap.add_argument("--log-every", type=int, default=10)
    ap.add_argument("--buffer-shards", type=int, default=8, help="shards shuffled together in memory")
    ap.add_argument("--init", default=None, metavar="MODEL.pt",
                    help="warm start: copy a model file's weights where names and shapes match (fresh runs only)")
    ap.add_argument("--grad-clip", type=float, default=None, help="clip the gradient norm (default off)")
    ap.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    ap.add_argument("--device", default="auto", help="auto (CUDA when present), cpu or cuda[:i]")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a model config field, e.g. --set skips=false --set n_hypotheses=8")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", default=None, help="require a checkpoint to resume")
    g.add_argument("--overwrite", action="store_true", help="start afresh even if RUN_DIR has a checkpoint")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--no-tensorboard", action="store_true")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    resume = True if args.resume else (False if args.overwrite else None)
    res = train(args.data_dir, args.out, args.config, args.steps, batch_size=args.batch_size, lr=args.lr,
                seed=args.seed, holdout=args.holdout, eval_every=args.eval_every, eval_batches=args.eval_batches,
                checkpoint_every=args.checkpoint_every, log_every=args.log_every,
                buffer_shards=args.buffer_shards, threads=args.threads, device=args.device, resume=resume,
                overrides=args.overrides, progress=not args.no_progress, tensorboard=not args.no_tensorboard,
                grad_clip=args.grad_clip, init=args.init)
    tr, te = res["train"], res["test"]
    how = f"resumed at step {res['start_step']}" if res["resumed"] else "fresh run"
    line = (f"{res['run_dir']}: step {res['step']} ({how}) on {res['device']}, {res['parameters']} parameters, "
            f"{res['time_s']:.1f} s, {res['samples_per_s']:.1f} samples/s")
    if tr:
        line += f"; train loss {tr['total']:.4f}"
    if te:
        line += f", held-out loss {te['total']:.4f} (image MAE {te['image']:.4f}, arm MAE {te['arm']:.4f})"
    print(line)
    return 0


if __name__ == "__main__":
    run_main(main)
