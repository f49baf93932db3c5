"""Saving and loading the files of a training run: the resumable run checkpoint (model, optimizer,
step, data position, RNG states, settings), the model file for inference, and warm starts from one.

The model-file format itself is learned.model.save_checkpoint / load_checkpoint; this module adds
the run directory's layout, atomic writes and the checks that decide whether a run may resume.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import torch

from tamp.errors import UserError
from tamp.datagen.store import Dataset
from tamp.fileio import write_with

from .config import ModelConfig
from .model import GoalPredictor, load_checkpoint, save_checkpoint
from .train_config import TRAJECTORY_KEYS

__all__ = ["CHECKPOINT", "MODEL", "CONFIG", "CKPT_FORMAT", "CKPT_VERSION", "RunPosition",
           "save_torch_atomic", "save_model_file", "load_model_file", "warm_start", "load_run_checkpoint",
           "settings_mismatch", "find_resumable", "restore", "save_run"]

CHECKPOINT, MODEL, CONFIG = "checkpoint.pt", "model.pt", "config.json"
CKPT_FORMAT = "learned-train-checkpoint"
CKPT_VERSION = 1


@dataclass(frozen=True)
class RunPosition:
    """Where a run stands: steps done, the data position (epoch, batches of it consumed), seconds spent."""
    step: int = 0
    epoch: int = 0
    batch_in_epoch: int = 0
    elapsed_s: float = 0.0


# ---- atomic files -----------------------------------------------------------------------------------

def save_torch_atomic(obj: Any, path: str | os.PathLike) -> Path:
    """torch.save(obj) to `path` atomically (tamp.fileio.write_with; a failed write is a one-line WriteError)."""
    return write_with(path, lambda f: torch.save(obj, f))


def save_model_file(model: GoalPredictor, path: str | os.PathLike, **extra: Any) -> Path:
    """learned.model.save_checkpoint to `path` atomically (tamp.fileio.write_with)."""
    return write_with(path, lambda f: save_checkpoint(model, f, **extra))


def load_model_file(run_dir: str | os.PathLike,
                    map_location: str | torch.device = "cpu") -> tuple[GoalPredictor, dict]:
    """(model, checkpoint dict) of RUN_DIR/model.pt (or a model file given directly); UserError if unusable."""
    p = Path(run_dir)
    path = p / MODEL if p.is_dir() else p
    if not path.exists():
        raise UserError(f"{path}: no trained model (run python -m learned.train first)")
    try:
        return load_checkpoint(path, map_location=map_location)
    except Exception as err:  # noqa: BLE001 - corrupt, truncated, or not a model file
        msg = str(err).splitlines()[0] if str(err) else ""
        raise UserError(f"{path}: unreadable or corrupt model file ({type(err).__name__}: {msg[:160]})") from None


def warm_start(model: GoalPredictor, path: str | os.PathLike) -> dict[str, Any]:
    """Copy the weights of the model file at `path` into `model` wherever name and shape agree;
    returns {"from", "copied", "new"} (counts of tensors) and "frames_copied" for the run's config.json."""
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


# ---- the run checkpoint ----------------------------------------------------------------------------

def load_run_checkpoint(path: str | os.PathLike) -> dict[str, Any]:
    """The run checkpoint at `path` (on the CPU); UserError when unreadable or not one of learned.train."""
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - any unreadable file is a user-level error
        raise UserError(f"{path}: unreadable checkpoint ({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}); "
                        "delete it or pass --overwrite") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != CKPT_FORMAT:
        raise UserError(f"{path}: not a training checkpoint of learned.train")
    return ckpt


def settings_mismatch(saved: Mapping[str, Any], cfg: ModelConfig, settings: Mapping[str, Any]) -> list[str]:
    """What differs between a checkpoint and the asked model config / trajectory settings, one line each."""
    diffs = []
    saved_cfg = saved.get("config", {})
    for k, v in cfg.to_dict().items():
        if saved_cfg.get(k) != v:
            diffs.append(f"{k}={saved_cfg.get(k)!r} (asked {v!r})")
    for k in TRAJECTORY_KEYS:
        if saved.get("train", {}).get(k) != settings[k]:
            diffs.append(f"{k}={saved.get('train', {}).get(k)!r} (asked {settings[k]!r})")
    return diffs


def find_resumable(run_dir: Path, resume: bool | None, ds: Dataset, fingerprint: str, cfg: ModelConfig,
                   settings: Mapping[str, Any]) -> dict[str, Any] | None:
    """The checkpoint in run_dir to resume, or None for a fresh run.

    resume None: resume when there is one; True: require one; False: ignore it. A checkpoint of
    another vocabulary or other settings is a UserError; other dataset content only a warning.
    """
    ckpt_path = run_dir / CHECKPOINT
    if resume is True and not ckpt_path.exists():
        raise UserError(f"{ckpt_path}: no checkpoint to resume")
    if resume is False or not ckpt_path.exists():
        return None
    ckpt = load_run_checkpoint(ckpt_path)
    vocab = list(ds.vocabulary)
    saved_vocab = list(ckpt.get("dataset", {}).get("vocabulary", []))
    if saved_vocab != vocab:
        raise UserError(f"{ds.root}: label vocabulary ({len(vocab)} labels) differs from the run's in "
                        f"{run_dir} ({len(saved_vocab)} labels); use the run's dataset or another --out")
    diffs = settings_mismatch(ckpt, cfg, settings)
    if diffs:
        raise UserError(f"{run_dir}: holds a run with other settings ({'; '.join(diffs[:4])}); "
                        "choose another --out or pass --overwrite")
    if ckpt.get("dataset", {}).get("fingerprint") != fingerprint:
        print(f"warning: {ds.root}: dataset content differs from the one {run_dir} was trained on "
              "(same vocabulary); resuming anyway", file=sys.stderr)
    return ckpt


def restore(ckpt: Mapping[str, Any], model: GoalPredictor, opt: torch.optim.Optimizer, device: torch.device,
            path: str | os.PathLike) -> RunPosition:
    """Load the checkpoint's model, optimizer and RNG states; returns its position. `path` names it in errors."""
    try:
        model.load_state_dict(ckpt["model"])
        opt.load_state_dict(ckpt["optimizer"])
    except (KeyError, RuntimeError, ValueError) as err:
        raise UserError(f"{path}: checkpoint does not fit the model ({str(err).splitlines()[0]})") from None
    torch.set_rng_state(ckpt["rng"]["torch"])
    if device.type == "cuda" and ckpt["rng"].get("cuda"):
        try:
            torch.cuda.set_rng_state_all(ckpt["rng"]["cuda"])
        except (RuntimeError, IndexError):
            pass
    return RunPosition(int(ckpt["step"]), int(ckpt["epoch"]), int(ckpt["batch_in_epoch"]),
                       float(ckpt.get("elapsed_s", 0.0)))


def _rng_state(device: torch.device) -> dict[str, Any]:
    rng: dict[str, Any] = {"torch": torch.get_rng_state()}
    if device.type == "cuda":
        rng["cuda"] = torch.cuda.get_rng_state_all()
    return rng


def save_run(run_dir: Path, model: GoalPredictor, opt: torch.optim.Optimizer, pos: RunPosition, device: torch.device,
             *, preset: str | None, settings: Mapping[str, Any], dataset_info: Mapping[str, Any]) -> None:
    """Write run_dir/checkpoint.pt (everything a resume needs) and run_dir/model.pt (weights, vocabulary,
    step, holdout, seed, dataset fingerprint, preset, the dataset's domain), both atomically."""
    save_torch_atomic({"format": CKPT_FORMAT, "version": CKPT_VERSION, "step": pos.step, "epoch": pos.epoch,
                       "batch_in_epoch": pos.batch_in_epoch, "elapsed_s": pos.elapsed_s, "model": model.state_dict(),
                       "optimizer": opt.state_dict(), "rng": _rng_state(device), "config": model.cfg.to_dict(),
                       "preset": preset, "train": dict(settings), "dataset": dict(dataset_info)},
                      run_dir / CHECKPOINT)
    save_model_file(model, run_dir / MODEL, vocabulary=list(dataset_info["vocabulary"]), step=pos.step,
                    holdout=float(settings["holdout"]), seed=int(settings["seed"]),
                    dataset_fingerprint=dataset_info["fingerprint"], preset=preset,
                    domain=dataset_info.get("domain"))
