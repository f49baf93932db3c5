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
  tb/              TensorBoard events, when tensorboardX (pip install 'tamp-imagine[tb]') is importable

A RUN_DIR holding a checkpoint of the same settings is resumed automatically (or --resume): the run
continues at the saved step with the saved optimizer, RNG and data position, so that (on CPU) the
result is bitwise that of an uninterrupted run. --steps is the total, not the number of new steps.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import torch

from tamp.cli import UserError, command_parser, run_main
from tamp.datagen.store import Dataset
from tamp.registry import get_domain
from tamp.fileio import write_text_atomic

from .checkpoint import CHECKPOINT, CONFIG, MODEL, RunPosition, find_resumable, restore, save_run, warm_start
from .config import PRESETS, ModelConfig
from .data import FrameStream, dataset_camera, dataset_domain
from .frames import MIN_FRAMES, fit_frames
from .model import GoalPredictor, count_parameters
from .prompted_data import PromptedDataset
from .recipes import load_recipe
from .train_config import DEFAULT_STEPS, TrainConfig, build_config, parse_overrides, resolve_device
from .train_data import (TrainBatches, dataset_fingerprint, epoch_seed, heldout_batches, open_data,
                         open_training_data)
from .train_loop import TrainLoop, heldout_loss
from .train_log import LOG, PARTS, RunLog, open_progress

__all__ = ["train", "main", "TrainConfig", "DEFAULT_STEPS", "build_parser", "config_from_args",
           "heldout_loss", "parse_overrides", "dataset_fingerprint", "resolve_device", "build_config", "open_data",
           "PARTS", "CHECKPOINT", "MODEL", "CONFIG", "LOG"]


# ---- setting a run up -------------------------------------------------------------------------------

@dataclass
class _Run:
    """The fixed context of one train() call."""
    tc: TrainConfig
    ds: Dataset
    cfg: ModelConfig
    preset: str | None
    run_dir: Path
    dev: torch.device
    fingerprint: str
    settings: dict[str, Any]
    dataset_info: dict[str, Any]

    def save(self, model: GoalPredictor, opt: torch.optim.Optimizer, pos: RunPosition) -> None:
        save_run(self.run_dir, model, opt, pos, self.dev, preset=self.preset, settings=self.settings,
                 dataset_info=self.dataset_info)


def _open_run(data_dir: str | os.PathLike | Dataset, out_dir: str | os.PathLike, tc: TrainConfig,
              model_config: str | ModelConfig | Mapping[str, Any],
              overrides: Mapping[str, Any] | Sequence[str] | None) -> _Run:
    ds = open_training_data(data_dir)
    vocab = list(ds.vocabulary)
    fingerprint = dataset_fingerprint(ds)
    cfg = build_config(model_config, len(vocab), overrides)
    recorded = getattr(ds, "manifest", {}).get("robot")  # the arm of the training images (datagen records it)
    if recorded and "robot" not in parse_overrides(overrides):
        cfg = cfg.replace(robot=recorded)
    if cfg.camera_anchor and not cfg.camera:  # the anchor's ray is the camera the training images came from
        cfg = cfg.replace(camera=_training_camera(ds))
    hooks = get_domain(dataset_domain(ds)).learned
    if (hooks is not None and hooks.height_unit is not None and isinstance(model_config, str)
            and "height_unit" not in parse_overrides(overrides)):  # the domain's unit, unless the run names one
        cfg = cfg.replace(height_unit=hooks.height_unit)
    if isinstance(ds, PromptedDataset):  # the domain sets the prompt's and the goal codes' sizes
        p = get_domain(dataset_domain(ds)).learned.prompt
        cfg = cfg.replace(prompt_dim=p.prompt_dim, goal_dim=p.goal_dim, option_goal_dim=p.option_goal_dim)
    run_dir = Path(out_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    dev = resolve_device(tc.device)
    if tc.threads:
        torch.set_num_threads(int(tc.threads))
    dataset_info = {"root": str(ds.root), "parts": ds.manifest.get("parts", [str(ds.root)]),
                    "problems": _training_problems(ds),
                    "fingerprint": fingerprint, "vocabulary": vocab,
                    "domain": dataset_domain(ds), "n_shards": len(ds.shards),
                    "trials": ds.manifest.get("counts", {}).get("trials")}
    return _Run(tc, ds, cfg, model_config if isinstance(model_config, str) else None, run_dir, dev, fingerprint,
                tc.settings(), dataset_info)


def _training_problems(ds: Dataset) -> list[str]:
    """The problem files the datasets were generated from (a shipped problem by its name), for the sampler to
    tell how a scene differs from its training worlds."""
    from tamp.problem import shipped_problems

    parts = ds.parts if isinstance(ds, PromptedDataset) else [ds]
    out = []
    for part in parts:
        problem = str(part.manifest.get("problem") or "")
        stem = Path(problem).stem
        out.append(stem if stem in shipped_problems() else problem)
    return [p for p in dict.fromkeys(out) if p]


def _training_camera(ds: Dataset) -> dict:
    """The one camera of the training data, as a config stores it (UserError when a dataset has none, or
    datasets disagree: one ray model cannot serve two cameras)."""
    parts = ds.parts if isinstance(ds, PromptedDataset) else [ds]
    cameras = [dataset_camera(p) for p in parts]
    if any(c is None for c in cameras):
        raise UserError(f"{ds.root}: camera_anchor needs the dataset's camera (in its manifest, or its problem file)")
    if any(c != cameras[0] for c in cameras[1:]):
        raise UserError(f"{', '.join(str(p.root) for p in parts)}: the datasets were taken with different cameras; "
                        "camera_anchor needs one")
    return dataclasses.asdict(cameras[0])


def _fit_frames(run: _Run, model: GoalPredictor) -> Any:
    stream = FrameStream(run.ds, split="train", batch_size=512, holdout=run.tc.holdout, shuffle=True,
                         seed=epoch_seed(run.tc.seed, 10**6 + 1), buffer_shards=run.tc.buffer_shards, epochs=1,
                         drop_last=False)  # every frame counts (small shards hold fewer than a batch)
    if stream.camera is None:
        raise UserError(f"{run.ds.root}: frame_fit needs the dataset's camera (in its manifest, or its problem file "
                        f"{run.ds.manifest.get('problem')!r}) to find each frame's object; pass --set frame_fit=false")
    frames = fit_frames(model, stream)
    if not frames["labels_fitted"]:  # the network then predicts whole poses, as with frame_fit off
        print(f"warning: {run.ds.root}: frame_fit found no label with {MIN_FRAMES} or more training frames "
              f"({frames['frames']} frames in all); no frame fitted", file=sys.stderr)
    return frames


def _start_model(run: _Run, ckpt: Mapping[str, Any] | None
                 ) -> tuple[GoalPredictor, torch.optim.Optimizer, RunPosition, dict | None, Any]:
    """(model, optimizer, position, warm-start info, fitted frames): resumed from ckpt, or fresh
    (seeded, optionally warm-started, its frames fitted)."""
    torch.manual_seed(run.tc.seed)
    model = GoalPredictor(run.cfg).to(run.dev)
    opt = torch.optim.Adam(model.parameters(), lr=run.tc.lr)
    pos = RunPosition()
    warm = frames = None
    if ckpt is not None:
        pos = restore(ckpt, model, opt, run.dev, run.run_dir / CHECKPOINT)
    else:
        if run.tc.init is not None:
            warm = warm_start(model, run.tc.init)
        if run.cfg.frame_fit and not (warm and warm.get("frames_copied")):
            frames = _fit_frames(run, model)
    model.train()
    return model, opt, pos, warm, frames


def _write_run_config(run: _Run, model: GoalPredictor, warm: dict | None, frames: Any) -> None:
    write_text_atomic(run.run_dir / CONFIG, json.dumps(
        {"preset": run.preset, "model": run.cfg.to_dict(), "train": run.settings, "dataset": run.dataset_info,
         "init": warm, "frames": frames, "device": str(run.dev), "torch": torch.__version__,
         "parameters": count_parameters(model)}, indent=1) + "\n")


def _test_batches(run: _Run) -> list[dict]:
    tc = run.tc
    out = heldout_batches(run.ds, tc.batch_size, tc.holdout, tc.eval_batches, tc.seed)
    if tc.eval_batches > 0 and not out:
        print(f"warning: {run.ds.root}: no held-out frames at holdout {tc.holdout}; no test loss is logged",
              file=sys.stderr)
    return out


def _summary(run: _Run, loop: TrainLoop, resumed: bool) -> dict[str, Any]:
    return {"run_dir": str(run.run_dir), "step": loop.step, "start_step": loop.start.step, "resumed": resumed,
            "device": str(run.dev), "parameters": count_parameters(loop.model),
            "time_s": time.perf_counter() - loop.t_call,
            "samples_per_s": loop.trained_samples / loop.train_time if loop.train_time > 0 else float("nan"),
            "train": loop.last_train, "test": loop.last_test, "vocabulary": run.dataset_info["vocabulary"],
            "dataset_fingerprint": run.fingerprint, "config": run.cfg.to_dict(), "tensorboard": loop.log.tb is not None,
            "paths": {k: str(run.run_dir / v) for k, v in
                      (("checkpoint", CHECKPOINT), ("model", MODEL), ("config", CONFIG), ("log", LOG))}}


def train(data_dir: str | os.PathLike | Dataset, out_dir: str | os.PathLike, config: TrainConfig | None = None, *,
          model_config: str | ModelConfig | Mapping[str, Any] = "fast",
          overrides: Mapping[str, Any] | Sequence[str] | None = None) -> dict[str, Any]:
    """Train (or resume) a run in out_dir for config.steps total steps; returns a summary dict.

    config: the training settings (default TrainConfig()); model_config: a preset name, ModelConfig or
    dict, with `overrides` ('key=value' strings or a dict) applied and num_labels taken from the dataset.
    Raises UserError for bad input (dataset, vocabulary, settings, checkpoint).
    Returns: run_dir, step, start_step, resumed, device, parameters, time_s (this call), samples_per_s
    (training only), train (loss parts averaged over the last log interval), test (last held-out loss
    parts, {} without held-out data), vocabulary, dataset_fingerprint, config (dict), tensorboard, paths.
    """
    if config is None:
        config = TrainConfig()
    if not isinstance(config, TrainConfig):
        raise TypeError(f"train(): config must be a TrainConfig, not {type(config).__name__} "
                        "(the model preset is model_config=...)")
    run = _open_run(data_dir, out_dir, config, model_config, overrides)
    ckpt = find_resumable(run.run_dir, config.resume, run.ds, run.fingerprint, run.cfg, run.settings)
    model, opt, start, warm, frames = _start_model(run, ckpt)
    _write_run_config(run, model, warm, frames)
    test_batches = _test_batches(run)
    log = RunLog(run.run_dir, start.step, tensorboard=config.tensorboard)
    batches = TrainBatches(run.ds, config.batch_size, config.holdout, config.seed, config.buffer_shards, start.epoch,
                           start.batch_in_epoch, prefetch=config.prefetch,
                           pin=run.dev.type == "cuda") if config.steps > start.step else None
    bar = open_progress(config.steps, start.step, config.progress)
    loop = TrainLoop(run, model, opt, batches, test_batches, log, bar, start)
    try:
        loop.run_steps()
    finally:
        bar.close()
        if batches is not None:
            batches.close()
        log.close()
    if config.steps > start.step or not (run.run_dir / MODEL).exists() or ckpt is None:
        run.save(model, opt, loop.position())
    if not loop.last_test and test_batches:
        loop.last_test = heldout_loss(model, test_batches, run.dev, config.seed)
    return _summary(run, loop, ckpt is not None)


# ---- command line -----------------------------------------------------------------------------------

_D = TrainConfig()  # the defaults of the flags


def build_parser() -> argparse.ArgumentParser:
    """The command line; every training flag's default is TrainConfig's."""
    ap = command_parser("python -m learned.train", description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.splitlines()[6:]))
    ap.add_argument("data_dir", nargs="+", help="dataset directory (python -m tamp.datagen); several train one "
                    "prompted model (labels without objects, objects named by colour)")
    ap.add_argument("--prompted", action="store_true", help="a prompted model from one dataset too")
    ap.add_argument("--recipe", default=None, help="a named training recipe (learned/recipes/NAME.yaml, or a path): "
                    "its preset, steps, seed and --set fields; flags given as well win")
    ap.add_argument("--out", required=True, help="run directory (created; resumed when it holds a checkpoint)")
    ap.add_argument("--config", default="fast", help=f"model preset: {', '.join(sorted(PRESETS))} (default fast)")
    ap.add_argument("--steps", type=int, default=_D.steps, help=f"total training steps (default {_D.steps})")
    ap.add_argument("--batch-size", type=int, default=_D.batch_size)
    ap.add_argument("--lr", type=float, default=_D.lr)
    ap.add_argument("--seed", type=int, default=_D.seed)
    ap.add_argument("--holdout", type=float, default=_D.holdout, help="share of trials held out for testing (by seed)")
    ap.add_argument("--eval-every", type=int, default=_D.eval_every, help="held-out loss every N steps")
    ap.add_argument("--eval-batches", type=int, default=_D.eval_batches, help="held-out batches per evaluation")
    ap.add_argument("--checkpoint-every", type=int, default=_D.checkpoint_every)
    ap.add_argument("--log-every", type=int, default=_D.log_every)
    ap.add_argument("--buffer-shards", type=int, default=_D.buffer_shards, help="shards shuffled together in memory")
    ap.add_argument("--init", default=_D.init, metavar="MODEL.pt",
                    help="warm start: copy a model file's weights where names and shapes match (fresh runs only)")
    ap.add_argument("--grad-clip", type=float, default=_D.grad_clip, help="clip the gradient norm (default off)")
    ap.add_argument("--threads", type=int, default=_D.threads, help="torch CPU threads")
    ap.add_argument("--device", default=_D.device, help="auto (CUDA when present), cpu or cuda[:i]")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a model config field, e.g. --set skips=false --set n_hypotheses=8")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", default=None, help="require a checkpoint to resume")
    g.add_argument("--overwrite", action="store_true", help="start afresh even if RUN_DIR has a checkpoint")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--no-tensorboard", action="store_true")
    return ap


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    """The TrainConfig of parsed command-line flags (the bar is on unless --no-progress)."""
    resume = True if args.resume else (False if args.overwrite else None)
    return TrainConfig(steps=args.steps, batch_size=args.batch_size, lr=args.lr, seed=args.seed, holdout=args.holdout,
                       eval_every=args.eval_every, eval_batches=args.eval_batches,
                       checkpoint_every=args.checkpoint_every, log_every=args.log_every,
                       buffer_shards=args.buffer_shards, grad_clip=args.grad_clip, threads=args.threads,
                       device=args.device, init=args.init, resume=resume, progress=not args.no_progress,
                       tensorboard=not args.no_tensorboard)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The flags, with a --recipe's settings as the defaults of the flags not given (its --set fields first)."""
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.recipe:
        recipe = load_recipe(args.recipe)
        ap.set_defaults(**{k.replace("-", "_"): v for k, v in recipe.items() if k != "set"})
        args = ap.parse_args(argv)
        args.overrides = recipe["set"] + args.overrides
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    data = args.data_dir if (args.prompted or len(args.data_dir) > 1) else args.data_dir[0]
    res = train(data, args.out, config_from_args(args), model_config=args.config, overrides=args.overrides)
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
