"""The settings of a training run: TrainConfig (every training knob, one default each), the model
config built from a preset and --set overrides, and the device a run asks for.

The command line (learned.train) takes its flag defaults from TrainConfig, so the API and the CLI
cannot disagree about them.
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import torch

from tamp.errors import UserError

from .config import PRESETS, ModelConfig, get_config

__all__ = ["TrainConfig", "DEFAULT_STEPS", "TRAJECTORY_KEYS", "SETTINGS_KEYS", "parse_overrides",
           "build_config", "resolve_device"]

DEFAULT_STEPS = 20000
# The keys of config.json's / the checkpoint's "train" section, in their saved order.
SETTINGS_KEYS = ("batch_size", "lr", "seed", "holdout", "buffer_shards", "steps", "eval_every", "eval_batches",
                 "checkpoint_every", "log_every", "grad_clip", "optimizer")
# Settings that change the training trajectory: a checkpoint resumes only when these agree.
TRAJECTORY_KEYS = ("batch_size", "lr", "seed", "holdout", "buffer_shards")
OPTIMIZERS = ("adam",)


@dataclass(frozen=True)
class TrainConfig:
    """Every setting of learned.train.train (the model itself is configured by a ModelConfig).

    steps is the total step count of the run (a resumed run trains up to it). eval_every,
    checkpoint_every and log_every below 1 count as 1. resume: None = resume when the run directory
    holds a checkpoint of the same settings, True = require one, False = start afresh.
    init: a model file whose weights warm-start a fresh run. Bad values raise UserError.
    """
    steps: int = DEFAULT_STEPS
    batch_size: int = 32
    lr: float = 1e-3
    seed: int = 0
    holdout: float = 0.1
    eval_every: int = 500
    eval_batches: int = 4
    checkpoint_every: int = 500
    log_every: int = 10
    buffer_shards: int = 8
    grad_clip: float | None = None
    optimizer: str = "adam"
    threads: int | None = None
    device: str = "auto"
    init: str | os.PathLike | None = None
    resume: bool | None = None
    progress: bool = False
    tensorboard: bool = True
    prefetch: int = 4

    def __post_init__(self) -> None:
        if self.steps < 0 or self.batch_size < 1 or self.lr <= 0 or not 0.0 <= self.holdout < 1.0:
            raise UserError("need steps >= 0, batch size >= 1, lr > 0 and 0 <= holdout < 1")
        if self.optimizer not in OPTIMIZERS:
            raise UserError(f"optimizer {self.optimizer!r}: not supported (choose from {', '.join(OPTIMIZERS)})")
        for name in ("eval_every", "checkpoint_every", "log_every"):
            object.__setattr__(self, name, max(1, int(getattr(self, name))))

    def replace(self, **changes: Any) -> "TrainConfig":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def settings(self) -> dict[str, Any]:
        """The "train" section of config.json and of the checkpoint (SETTINGS_KEYS, typed)."""
        return {"batch_size": int(self.batch_size), "lr": float(self.lr), "seed": int(self.seed),
                "holdout": float(self.holdout), "buffer_shards": int(self.buffer_shards), "steps": int(self.steps),
                "eval_every": self.eval_every, "eval_batches": int(self.eval_batches),
                "checkpoint_every": self.checkpoint_every, "log_every": self.log_every,
                "grad_clip": self.grad_clip, "optimizer": self.optimizer}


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


def resolve_device(device: str = "auto") -> torch.device:
    """"auto" -> CUDA when present, else CPU; a CUDA device on a machine without one is a UserError."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise UserError(f"--device {device}: CUDA is not available on this machine")
    try:
        return torch.device(device)
    except RuntimeError as err:
        raise UserError(f"--device {device}: {err}") from None
