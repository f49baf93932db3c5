"""The ablations of Paxton et al. on one dataset: train each variant for the same steps, evaluate, compare.

    python -m learned.ablate DATA_DIR --out DIR [--steps 5000] [--config fast] [--batch-size 32]
        [--seed 0] [--holdout 0.1] [--batches N] [--set key=value ...] [--threads T] [--device auto]

Baseline: the preset with U-Net skips, 32-d noise, dropout 0.125 and N_H = 4 (the paper's final model).
Each variant changes one knob: no skips, no noise (0-d), dropout 0.5, N_H = 1. A variant whose config
equals another's shares its run. Runs go to DIR/runs/<name> (each resumable: rerunning continues them),
and DIR/ablation.md / ablation.json put the held-out metrics side by side, with the direction and size
of each effect (variant / baseline) next to what the papers report.
"""
from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from tamp.cli import run_main
from tamp.fileio import write_text_atomic

from .eval_metrics import METRICS
from .eval_report import format_metric as _f
from .evaluate import evaluate
from .train import train
from .train_config import TrainConfig, build_config, parse_overrides
from .train_data import open_data

__all__ = ["ablate", "main", "BASELINE", "VARIANTS", "COMPARISONS"]

BASELINE = {"skips": True, "noise_dim": 32, "dropout": 0.125, "n_hypotheses": 4}
VARIANTS: dict[str, dict[str, Any]] = {
    "baseline": {},
    "no_skips": {"skips": False},
    "no_noise": {"noise_dim": 0},
    "dropout_0.5": {"dropout": 0.5},
    "nh_1": {"n_hypotheses": 1},
}
# (comparison, variant, the papers' finding; paper ratios variant/baseline of image error and pose error)
COMPARISONS: list[tuple[str, str, str, float | None, float | None]] = [
    ("skips vs no skips", "no_skips",
     "without skips: image error 5.01e-4 vs 1.21e-4, pose error 9.61e-5 vs 5.51e-5; images far blurrier",
     5.01e-4 / 1.21e-4, 9.61e-5 / 5.51e-5),
    ("noise 32 vs 0", "no_noise",
     "without noise: image error 1.85e-4 vs 1.21e-4 ('comparable'), pose error 8.60e-5 vs 5.51e-5; "
     "'somewhat inconclusive', no effect at high dropout", 1.85e-4 / 1.21e-4, 8.60e-5 / 5.51e-5),
    ("dropout 0.125 vs 0.5", "dropout_0.5",
     "no number: dropout 0.5 blurs the predictions; 0.125-0.25 was best", None, None),
    ("N_H 4 vs 1", "nh_1",
     "no number: N_H = 4 used, since one hypothesis averages disjoint goals (blurry mean predictions)", None, None),
]
SAME = 0.02  # |ratio - 1| below this counts as no effect
# metrics compared in the effects table: (key, short name)
EFFECT_METRICS = [("image_mae_best", "image MAE"), ("pos_err_cm_median", "pos err"),
                  ("ori_err_deg_median", "ori err"), ("coverage_2cm", "coverage@2cm"),
                  ("label_acc_best", "next label acc")]


def _ratio(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or not math.isfinite(a) or not math.isfinite(b) or b == 0:
        return None
    return a / b


def ablate(data_dir: str | os.PathLike, out_dir: str | os.PathLike, training: TrainConfig | None = None,
           config: str = "fast", *, overrides: Mapping[str, Any] | Sequence[str] | None = None,
           eval_batches: int | None = None, variants: Sequence[str] | None = None) -> dict[str, Any]:
    """Train each ablation variant with the same `training` settings (default TrainConfig(steps=5000)) and
    evaluate it; writes out_dir/ablation.md and ablation.json; returns
    {"runs": {name: {"overrides", "run", "metrics", "shared_with"}}, "effects": [...], "files": {...}}."""
    tc = training or TrainConfig(steps=5000)
    steps, batch_size, seed, holdout, device, progress = (tc.steps, tc.batch_size, tc.seed, tc.holdout, tc.device,
                                                          tc.progress)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ds = open_data(data_dir)
    base_ov = {**parse_overrides(overrides), **BASELINE}
    names = list(variants) if variants else list(VARIANTS)
    if "baseline" not in names:
        names.insert(0, "baseline")
    runs: dict[str, dict[str, Any]] = {}
    by_config: dict[str, str] = {}
    for name in names:
        ov = {**base_ov, **VARIANTS[name]}
        cfg = build_config(config, len(ds.vocabulary), ov)
        key = json.dumps(cfg.to_dict(), sort_keys=True)
        if key in by_config:  # coincides with a run already made
            src = by_config[key]
            runs[name] = {**runs[src], "shared_with": src, "overrides": VARIANTS[name]}
            continue
        by_config[key] = name
        run_dir = out / "runs" / name
        if progress:
            print(f"[ablate] {name}: {VARIANTS[name] or 'baseline'} -> {run_dir}", flush=True)
        res = train(ds, run_dir, tc, model_config=cfg)
        ev = evaluate(run_dir, ds, batches=eval_batches, device=device)
        runs[name] = {"overrides": VARIANTS[name], "run": str(run_dir), "metrics": ev["metrics"],
                      "test_loss": res["test"].get("total"), "train_loss": res["train"].get("total"),
                      "parameters": res["parameters"], "samples_per_s": res["samples_per_s"], "shared_with": None}
    effects = []
    base = runs["baseline"]["metrics"]
    for title, variant, paper, paper_img, paper_pose in COMPARISONS:
        if variant not in runs:
            continue
        vm = runs[variant]["metrics"]
        row = {"comparison": title, "variant": variant, "paper": paper, "paper_image_ratio": paper_img,
               "paper_pose_ratio": paper_pose, "shared_with": runs[variant]["shared_with"], "ratios": {}}
        for key, _ in EFFECT_METRICS:
            row["ratios"][key] = _ratio(vm.get(key), base.get(key))
        effects.append(row)
    result = {"data_dir": str(ds.root), "steps": steps, "config": config, "batch_size": batch_size, "seed": seed,
              "holdout": holdout, "baseline": base_ov, "runs": runs, "effects": effects,
              "files": {"md": str(out / "ablation.md"), "json": str(out / "ablation.json")}}
    write_text_atomic(out / "ablation.json", json.dumps(result, indent=1) + "\n")
    write_text_atomic(out / "ablation.md", write_markdown(result))
    return result


def _effect_text(key: str, r: float | None) -> str:
    if r is None:
        return "n/a"
    lower = METRICS[key][1]
    if abs(r - 1.0) < SAME:
        return f"{r:.2f}x (~same)"
    worse = (r > 1.0) if lower else (r < 1.0)
    return f"{r:.2f}x ({'worse' if worse else 'better'})"


def _agreement(ours: float | None, paper: float) -> str:
    if ours is None:
        return "n/a"
    if abs(ours - 1.0) < SAME:
        return "no effect here"
    return "same direction" if (ours > 1.0) == (paper > 1.0) else "opposite direction"


def write_markdown(res: dict[str, Any]) -> str:
    names = list(res["runs"])
    lines = [f"# Ablations on `{res['data_dir']}`", "",
             f"Preset `{res['config']}`, {res['steps']} steps at batch {res['batch_size']}, seed {res['seed']}, "
             f"held-out share {res['holdout']}. Baseline: " + ", ".join(f"{k}={v}" for k, v in res["baseline"].items())
             + ". Each variant changes one knob; metrics on the held-out trials (learned.evaluate).", "",
             "| metric | " + " | ".join(f"{n}" for n in names) + " |",
             "|---|" + "---:|" * len(names)]
    lines.append("| changed | " + " | ".join(
        (", ".join(f"{k}={v}" for k, v in res["runs"][n]["overrides"].items()) or "-")
        + (f" (= {res['runs'][n]['shared_with']})" if res["runs"][n].get("shared_with") else "") for n in names) + " |")
    for key, (desc, _, _) in METRICS.items():
        lines.append(f"| {desc.replace('|', '&#124;')} | " + " | ".join(_f(res["runs"][n]["metrics"].get(key)) for n in names) + " |")
    lines.append("| held-out loss (total) | " + " | ".join(_f(res["runs"][n].get("test_loss")) for n in names) + " |")
    lines += ["", "## Effects (variant / baseline; for error metrics > 1 means the variant is worse)", "",
              "| comparison | " + " | ".join(s for _, s in EFFECT_METRICS) + " | papers (variant / baseline) |",
              "|---|" + "---|" * len(EFFECT_METRICS) + "---|"]
    for e in res["effects"]:
        cells = [_effect_text(k, e["ratios"][k]) for k, _ in EFFECT_METRICS]
        paper = e["paper"]
        if e["paper_image_ratio"] is not None:
            paper = f"image {e['paper_image_ratio']:.1f}x, pose {e['paper_pose_ratio']:.1f}x worse ({paper})"
        lines.append(f"| {e['comparison']} | " + " | ".join(cells) + f" | {paper} |")
    lines += ["", "Agreement with the papers (direction of the image and position effects):", ""]
    for e in res["effects"]:
        ri, rp = e["ratios"].get("image_mae_best"), e["ratios"].get("pos_err_cm_median")
        if e["paper_image_ratio"] is None:
            lines.append(f"- {e['comparison']}: no paper number; ours image {_effect_text('image_mae_best', ri)}, "
                         f"position {_effect_text('pos_err_cm_median', rp)}.")
            continue
        word = [_agreement(ri, e["paper_image_ratio"]), _agreement(rp, e["paper_pose_ratio"])]
        lines.append(f"- {e['comparison']}: image {_effect_text('image_mae_best', ri)} vs paper "
                     f"{e['paper_image_ratio']:.1f}x ({word[0]}); position "
                     f"{_effect_text('pos_err_cm_median', rp)} vs paper {e['paper_pose_ratio']:.1f}x ({word[1]}).")
    lines += ["", "The papers' numbers are from 300k steps on 7500 trials with the paper-sized network; a short run "
              "of a smaller preset measures the direction more reliably than the size."]
    return "\n".join(lines) + "\n"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m learned.ablate", description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.splitlines()[4:]))
    ap.add_argument("data_dir")
    ap.add_argument("--out", required=True, help="directory for runs/, ablation.md, ablation.json")
    ap.add_argument("--steps", type=int, default=5000, help="training steps per variant")
    ap.add_argument("--config", default="fast", help="model preset (default fast)")
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--holdout", type=float, default=0.1)
    ap.add_argument("--batches", type=int, default=None, help="held-out batches per evaluation (default all)")
    ap.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=None)
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a model field for all variants (the ablated knobs are set per variant)")
    ap.add_argument("--eval-every", type=int, default=500)
    ap.add_argument("--checkpoint-every", type=int, default=500)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--device", default="auto")
    ap.add_argument("--no-progress", action="store_true")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    training = TrainConfig(steps=args.steps, batch_size=args.batch_size, lr=args.lr, seed=args.seed,
                           holdout=args.holdout, threads=args.threads, device=args.device,
                           progress=not args.no_progress, eval_every=args.eval_every,
                           checkpoint_every=args.checkpoint_every, tensorboard=False)
    res = ablate(args.data_dir, args.out, training, args.config, overrides=args.overrides, eval_batches=args.batches,
                 variants=args.variants)
    for e in res["effects"]:
        print(f"{e['comparison']}: image {_effect_text('image_mae_best', e['ratios']['image_mae_best'])}, "
              f"position {_effect_text('pos_err_cm_median', e['ratios']['pos_err_cm_median'])}")
    print(f"wrote {res['files']['md']}")
    return 0


if __name__ == "__main__":
    run_main(main)
