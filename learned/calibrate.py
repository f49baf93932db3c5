"""Calibrate a model's value V(h) on held-out trials (Platt scaling of its logit), without retraining.

    python -m learned.calibrate WEIGHTS.pt DATA_DIR [DATA_DIR ...] [--batches 40] [--dry-run]

The held-out trials of the datasets (the split training never saw) are cut in two by trial seed: the scale
p = sigmoid(a * logit(V) + b) is fitted on one half and judged on the other (ECE and AUC before and after,
printed). The fit is written into the config.json beside the weights (`value_calibration`), where the
learned sampler reads it; a monotone scale leaves the value's ranking (AUC) as it was.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from tamp.cli import UserError, run_main
from tamp.fileio import write_text_atomic

from .metrics import expected_calibration_error, roc_auc
from .platt import apply_platt, logit

def fit_platt(values: np.ndarray, success: np.ndarray, iterations: int = 50) -> tuple[float, float]:
    """(a, b) of the logistic fit of success on logit(values), by damped Newton steps on the log-likelihood
    from a = b = 0 (a tiny ridge keeps it finite when the classes separate)."""
    x, y = logit(values), np.asarray(success, float)
    X = np.stack([x, np.ones_like(x)], 1)

    def loss(w: np.ndarray) -> float:
        z = X @ w
        return float(np.sum(np.logaddexp(0.0, z) - y * z) + 5e-4 * w @ w)

    w = np.zeros(2)
    for _ in range(iterations):
        p = 1 / (1 + np.exp(-(X @ w)))
        grad = X.T @ (p - y) + 1e-3 * w
        hess = (X * (p * (1 - p))[:, None]).T @ X + 1e-3 * np.eye(2)
        step, here = np.linalg.solve(hess, grad), loss(w)
        while loss(w - step) > here and np.abs(step).max() > 1e-12:
            step = step / 2
        w = w - step
        if np.abs(step).max() < 1e-9:
            break
    return float(w[0]), float(w[1])


def held_out_values(weights: str | Path, data_dirs: list[str], batches: int, batch_size: int = 64
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(V(h), success, trial seed) of held-out frames of the datasets, as the model reads them."""
    import torch

    from .data import FrameStream, model_inputs
    from .train_data import to_device
    from .model import load_checkpoint
    from .train_data import open_training_data

    model, ckpt = load_checkpoint(weights)
    model.eval()
    ds = open_training_data(list(data_dirs) if model.cfg.prompt_dim else data_dirs[0])
    stream = FrameStream(ds, split="test", batch_size=batch_size, holdout=float(ckpt.get("holdout", 0.1)),
                         shuffle=False, epochs=1)
    vals, succ, seeds = [], [], []
    g = torch.Generator().manual_seed(0)
    with torch.no_grad():
        for i, b in enumerate(stream):
            if i >= batches:
                break
            bd = to_device(b, torch.device("cpu"))
            noise = torch.rand(b["image"].shape[0], model.cfg.noise_dim, generator=g) if model.cfg.noise_dim else None
            out = model(bd["image"], bd["ee"], bd["gripper"], bd["prev_label"], bd["action"], noise=noise,
                        **model_inputs(bd))
            vals.append(out["value"].float().numpy().reshape(-1))
            succ.append(b["success"].numpy().reshape(-1))
            seeds.append(b["trial_seed"].numpy().reshape(-1))
    if not vals:
        raise UserError(f"{', '.join(data_dirs)}: no held-out frames to calibrate on")
    return np.concatenate(vals), np.concatenate(succ), np.concatenate(seeds)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m learned.calibrate", description=__doc__.splitlines()[0])
    ap.add_argument("weights", help="the model file (its config.json beside it gets the calibration)")
    ap.add_argument("data_dir", nargs="+", help="datasets whose held-out trials calibrate it")
    ap.add_argument("--batches", type=int, default=40, help="held-out batches of 64 frames read")
    ap.add_argument("--dry-run", action="store_true", help="print the figures, write nothing")
    args = ap.parse_args(argv)
    config = Path(args.weights).parent / "config.json"
    if not config.is_file():
        raise UserError(f"{config}: no config.json beside the weights to store the calibration in")
    v, y, seed = held_out_values(args.weights, args.data_dir, args.batches)
    fit = (seed * 40503 % 2**16) % 2 == 0  # half the held-out trials fit, the other half judge
    a, b = fit_platt(v[fit], y[fit])
    cal = {"a": a, "b": b}
    after = np.array([apply_platt(x, cal) for x in v[~fit]])
    print(f"{int(fit.sum())} frames fit, {int((~fit).sum())} judge (held-out trials of {', '.join(args.data_dir)}):")
    print(f"  before: ECE {expected_calibration_error(v[~fit], y[~fit]):.3f}, AUC {roc_auc(v[~fit], y[~fit]):.3f}")
    print(f"  after:  ECE {expected_calibration_error(after, y[~fit]):.3f}, AUC {roc_auc(after, y[~fit]):.3f} "
          f"(a {a:.3f}, b {b:.3f})")
    if not args.dry_run:
        doc = json.loads(config.read_text())
        doc["value_calibration"] = {**cal, "data": list(args.data_dir), "frames": int(fit.sum())}
        write_text_atomic(config, json.dumps(doc, indent=1) + "\n")
        print(f"wrote value_calibration into {config}")
    return 0


if __name__ == "__main__":
    run_main(main)
