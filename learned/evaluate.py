"""Evaluate a trained goal predictor on the held-out trials of a dataset.

    python -m learned.evaluate RUN_DIR DATA_DIR [--out DIR] [--batches N] [--batch-size 64]
        [--examples 6] [--holdout H] [--seed 0] [--device auto]

Held-out = the trials FrameStream(split="test") selects with the run's holdout share (by trial seed;
none of them was trained on). The network runs in eval mode (no dropout) with noise z from a fixed
generator. Per sample, the N hypotheses are one set; the metrics are

  image_mae_best / _mean   pixel MAE (0-1 scale) of the best hypothesis (lowest MAE) / over all
  pos_err_cm_*             best-of-N distance of the goal ee position, cm (median and mean)
  ori_err_deg_*            best-of-N angle of the goal ee orientation, deg, modulo the grasp half-turn
  gripper_err              best-of-N |gripper opening error| (0-1 units; gripper_err_mm in mm)
  winner_*                 the same errors of the single hypothesis with the lowest MHP cost (the one
                           the loss trains); label_acc_best = its next-label accuracy
  label_acc_h0             next-label accuracy of hypothesis 0
  value_acc / value_auc    V(h) of the input state against the trial's success (threshold 0.5; ROC AUC)
  value_ece                V(h)'s expected calibration error (10 equal-width bins; reliability.png plots them)
  prior_top1               p(a|h) top-1 = the action taken, on frames of successful trials
  coverage_2cm             share of held-out goals with some hypothesis within 2 cm
  winner_share             how often each hypothesis wins (MHP diversity)

Writes DIR (default RUN_DIR)/eval.md, eval.json (with the reliability bins, value_reliability),
imagined.png (rows: examples; columns: the input image, the true goal and the N imagined goals, titled
with the action label) and reliability.png (V(h)'s reliability diagram).
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch

from tamp.cli import UserError, command_parser, run_main
from tamp.registry import get_domain
from tamp.datagen.store import Dataset
from tamp.fileio import write_text_atomic

from .checkpoint import load_model_file
from .data import FrameStream, dataset_domain, model_inputs, model_targets
# the metric table and summary (eval_metrics), the written report (eval_report)
from .eval_metrics import RAISED_PX, layout_metrics, option_start_labels, summarize, yaw_errors
from .eval_report import format_metric, plot_imagined, plot_reliability, write_markdown
from .loss import changed_pixels, hypothesis_costs
from .metrics import hypothesis_errors
from .model import GoalPredictor
from .train_config import resolve_device
from .train_data import open_training_data, to_device

__all__ = ["evaluate", "load_run", "summarize", "write_markdown", "plot_imagined", "plot_reliability", "main"]


def load_run(run_dir: str | os.PathLike, map_location: str | torch.device = "cpu") -> tuple[GoalPredictor, dict]:
    """(model, checkpoint dict) of RUN_DIR/model.pt (or a model file given directly); UserError if unusable."""
    return load_model_file(run_dir, map_location=map_location)


@torch.no_grad()
def evaluate(run_dir: str | os.PathLike, data_dir: str | os.PathLike | Dataset, *, out_dir: str | os.PathLike | None = None,
             batches: int | None = None, batch_size: int = 64, holdout: float | None = None, examples: int = 6,
             seed: int = 0, device: str = "auto", write: bool = True) -> dict[str, Any]:
    """Metrics of RUN_DIR's model on DATA_DIR's held-out trials; writes eval.md/eval.json/imagined.png
    into out_dir (default run_dir) when `write`. Returns {"metrics", "run_dir", "data_dir", "holdout",
    "step", "config", "files"}; undefined metrics (e.g. AUC with one class) are None."""
    dev = resolve_device(device)
    model, ckpt = load_run(run_dir, map_location="cpu")
    model.to(dev).eval()
    cfg = model.cfg
    # a prompted model reads the dataset's labels as roles and its objects as prompts
    ds = open_training_data([data_dir] if cfg.prompt_dim else data_dir)
    hooks = get_domain(dataset_domain(ds)).learned
    vocab = list(ckpt.get("vocabulary") or [])
    if vocab and vocab != list(ds.vocabulary):
        raise UserError(f"{ds.root}: label vocabulary ({len(ds.vocabulary)} labels) differs from the model's "
                        f"({len(vocab)} labels) in {run_dir}")
    if not vocab:
        vocab = list(ds.vocabulary)
    if len(vocab) != cfg.num_labels:
        raise UserError(f"{ds.root}: {len(vocab)} labels but the model has {cfg.num_labels}")
    holdout = float(ckpt.get("holdout", 0.1) if holdout is None else holdout)
    stream = FrameStream(ds, split="test", batch_size=batch_size, holdout=holdout, shuffle=False, epochs=1)
    g = torch.Generator().manual_seed(int(seed) + 104729)
    keys = ("image_mae", "pos_err_m", "ori_err_deg", "gripper_err", "label_correct")
    acc: dict[str, list] = {k: [] for k in keys + ("winner", "value", "success", "prior_correct", "trial_seed",
                                                  "option_start", "locate_err_px", "anchor_err_cm", "yaw_err_deg",
                                                  "change_mae", "change_mae_copy", "spread_cm", "raised")}
    starts = np.array(sorted(option_start_labels(vocab)), dtype=np.int64)
    shown: list[dict] = []
    spare: list[dict] = []
    for bi, b in enumerate(stream):
        if batches is not None and bi >= batches:
            break
        bd = to_device(b, dev)
        bs = b["image"].shape[0]
        noise = torch.rand(bs, cfg.noise_dim, generator=g).to(dev) if cfg.noise_dim else None
        out = model(bd["image"], bd["ee"], bd["gripper"], bd["prev_label"], bd["action"], noise=noise,
                    **model_inputs(bd))
        winner = hypothesis_costs(out, model_targets(bd), cfg)["total"].argmin(1)
        o = {k: out[k].float().cpu().numpy() for k in ("image", "arm", "gripper", "label_logits")}
        t = {k: b[k].numpy() for k in ("goal_image", "goal_arm", "goal_gripper", "next_label")}
        e = hypothesis_errors(o, t, hooks.orientation_error_deg)
        for k in keys:
            acc[k].append(e[k])
        acc["winner"].append(winner.cpu().numpy())
        acc["value"].append(out["value"].float().cpu().numpy())
        acc["success"].append(b["success"].numpy())
        pred = out["prior_logits"].argmax(-1).cpu().numpy()
        success = b["success"].numpy() > 0.5
        if cfg.prompt_dim:  # the taken option is candidate 0, on option-start frames
            acc["prior_correct"].append(np.where(success & (b["prior_valid"].numpy() > 0.5), pred == 0, np.nan))
        else:
            acc["prior_correct"].append(np.where(success, pred == b["action"].numpy(), np.nan))
        acc["yaw_err_deg"].append(yaw_errors(out, b, cfg))
        xyz = o["arm"][..., :3]  # how far apart the hypotheses are: the largest pairwise distance (cm)
        acc["spread_cm"].append(100.0 * np.linalg.norm(xyz[:, :, None] - xyz[:, None], axis=-1).max((1, 2)))
        changed = changed_pixels(b["image"], b["goal_image"]).numpy()[:, None]            # (B,1,H,W)
        err = np.abs(o["image"] - b["goal_image"].numpy()[:, None]).mean(2)               # (B,N,H,W)
        n_changed = np.maximum(changed.reshape(bs, -1).sum(-1), 1.0)
        acc["change_mae"].append((err * changed).reshape(bs, cfg.n_hypotheses, -1).sum(-1) / n_changed[:, None])
        copy = np.abs(b["image"].numpy() - b["goal_image"].numpy()).mean(1)[:, None]
        acc["change_mae_copy"].append((copy * changed).reshape(bs, -1).sum(-1) / n_changed)
        acc["trial_seed"].append(b["trial_seed"].numpy())
        acc["option_start"].append(np.isin(b["action"].numpy(), starts))
        err_px = np.full(bs, np.nan)
        if out.get("target") is not None and "ref_px" in b:
            d = (out["target"][:, :2].float().cpu().numpy() - b["ref_px"].numpy()) * 0.5 * (cfg.image_size - 1)
            err_px = np.where(b["ref_valid"].numpy() > 0.5, np.linalg.norm(d, axis=1), np.nan)
        acc["locate_err_px"].append(err_px)
        err_cm = np.full(bs, np.nan)
        if out.get("anchor") is not None and "ref_xyz" in b:
            d = out["anchor"].float().cpu().numpy() - b["ref_xyz"].numpy()
            err_cm = np.where(b["ref_valid"].numpy() > 0.5, 100.0 * np.linalg.norm(d, axis=1), np.nan)
        acc["anchor_err_cm"].append(err_cm)
        raised = np.zeros(bs, bool)  # the object stands on another one: its pixel is off its column's foot
        if "ref_foot_px" in b:
            off = (b["ref_px"].numpy() - b["ref_foot_px"].numpy()) * 0.5 * (cfg.image_size - 1)
            raised = (np.linalg.norm(off, axis=1) > RAISED_PX) & (b["ref_valid"].numpy() > 0.5)
        acc["raised"].append(raised)
        if len(shown) < examples:  # distinct actions, at most 2 per trial, first; in held-out order
            have = {s["action"] for s in shown}
            per_trial: dict[int, int] = {}
            for s in shown:
                per_trial[s["trial"]] = per_trial.get(s["trial"], 0) + 1
            vnext = out["value_next"].float().cpu().numpy()
            for i in range(bs):
                a = int(b["action"][i])
                ex = {"input": b["image"][i].permute(1, 2, 0).numpy(), "goal": b["goal_image"][i].permute(1, 2, 0).numpy(),
                      "hyp": o["image"][i].transpose(0, 2, 3, 1), "action": a, "label": vocab[a],
                      "pos_cm": e["pos_err_m"][i] * 100.0, "value_next": vnext[i], "winner": int(winner[i]),
                      "success": bool(b["success"][i] > 0.5), "trial": int(b["trial_seed"][i])}
                if a not in have and per_trial.get(ex["trial"], 0) < 2 and len(shown) < examples:
                    shown.append(ex)
                    have.add(a)
                    per_trial[ex["trial"]] = per_trial.get(ex["trial"], 0) + 1
                elif len(spare) < examples:
                    spare.append(ex)
    if not acc["winner"]:
        raise UserError(f"{ds.root}: no held-out frames (holdout {holdout}); use a larger dataset or --holdout")
    cat = {k: np.concatenate(v) for k, v in acc.items()}
    metrics = summarize(cat, cfg.n_hypotheses, hooks.gripper_max)
    metrics.update(layout_metrics(ds, cat["trial_seed"], cat["pos_err_m"].min(1) * 100.0))
    shown = (shown + spare)[:examples]
    result = {"metrics": metrics, "run_dir": str(run_dir), "data_dir": str(ds.root), "holdout": holdout,
              "step": ckpt.get("step"), "config": cfg.to_dict(), "preset": ckpt.get("preset"), "files": {}}
    if write:
        out_path = Path(out_dir) if out_dir is not None else (Path(run_dir) if Path(run_dir).is_dir() else Path(run_dir).parent)
        out_path.mkdir(parents=True, exist_ok=True)
        files = {"json": out_path / "eval.json", "md": out_path / "eval.md", "png": out_path / "imagined.png",
                 "reliability": out_path / "reliability.png"}
        result["files"] = {k: str(v) for k, v in files.items()}
        write_text_atomic(files["json"], json.dumps(result, indent=1) + "\n")
        write_text_atomic(files["md"], write_markdown(result))
        plot_imagined(shown, files["png"], cfg.n_hypotheses)
        plot_reliability(metrics["value_reliability"], files["reliability"], metrics.get("value_ece"),
                         metrics.get("value_auc"))
    return result


def build_parser() -> argparse.ArgumentParser:
    ap = command_parser("python -m learned.evaluate", description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.splitlines()[4:]))
    ap.add_argument("run_dir", help="training run directory (holds model.pt), or a model file")
    ap.add_argument("data_dir", help="dataset directory; its held-out trials are evaluated")
    ap.add_argument("--out", default=None, help="where to write eval.md/eval.json/imagined.png/reliability.png "
                                                "(default RUN_DIR)")
    ap.add_argument("--batches", type=int, default=None, help="at most N held-out batches (default all)")
    ap.add_argument("--batch-size", type=int, default=64)
    ap.add_argument("--holdout", type=float, default=None, help="held-out share (default: the run's)")
    ap.add_argument("--examples", type=int, default=6, help="rows of imagined.png")
    ap.add_argument("--seed", type=int, default=0, help="seed of the noise z")
    ap.add_argument("--device", default="auto")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    res = evaluate(args.run_dir, args.data_dir, out_dir=args.out, batches=args.batches, batch_size=args.batch_size,
                   holdout=args.holdout, examples=args.examples, seed=args.seed, device=args.device)
    m = res["metrics"]
    print(f"{m['n_samples']} held-out frames of {m['n_trials']} trials: image MAE {format_metric(m['image_mae_best'])} (best) "
          f"{format_metric(m['image_mae_mean'])} (mean); position {format_metric(m['pos_err_cm_median'])} cm median; orientation "
          f"{format_metric(m['ori_err_deg_median'])} deg median; next label {format_metric(m['label_acc_best'])}; value acc "
          f"{format_metric(m['value_acc'])} AUC {format_metric(m['value_auc'])} ECE {format_metric(m['value_ece'])}; "
          f"prior {format_metric(m['prior_top1'])}; coverage@2cm "
          f"{format_metric(m['coverage_2cm'])}")
    print(f"wrote {res['files']['md']}, {res['files']['json']}, {res['files']['png']}, {res['files']['reliability']}")
    return 0


if __name__ == "__main__":
    run_main(main)
