"""The per-label frame of the goal pose: a least-squares fit, from the training frames, of each
label's goal on the tool pose and the position of the label's object.

Most sub-actions are exact functions of one of the two ("5 cm above the block", "5 cm up from
here"); a network that must rediscover them through sigmoid gates or its own regression stays
centimetres off for thousands of steps. With the fit in place (GoalPredictor.frame) the network
predicts only the residual: the choices (grasp yaw) and what the fit cannot explain.
"""
from __future__ import annotations

from typing import Iterable, Mapping

import numpy as np
import torch

from .model import ANCHOR_DIM, GoalPredictor

MIN_FRAMES = 20  # fewer frames of a label than this: its frame stays zero (the network predicts the pose)
RIDGE = 1e-6


def _lstsq(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    A = X.T @ X + RIDGE * np.eye(X.shape[1])
    return np.linalg.solve(A, X.T @ y)


def fit_frames(model: GoalPredictor, batches: Iterable[Mapping[str, torch.Tensor]], max_frames: int = 20000) -> dict:
    """Fit model.frame_* from batches holding ee, goal_arm, action, ref_xyz and ref_valid; zero the
    decoder's pose outputs so the network's residual starts at nought. Returns a summary for logs."""
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("ee", "goal_arm", "action", "ref_xyz", "ref_valid")}
    n = 0
    for b in batches:
        for k in cols:
            cols[k].append(b[k].numpy())
        n += len(b["action"])
        if n >= max_frames:
            break
    if not n:
        return {"frames": 0, "labels_fitted": 0}
    ee, goal, action, obj, valid = (np.concatenate(cols[k]) for k in ("ee", "goal_arm", "action", "ref_xyz", "ref_valid"))
    L, D = model.cfg.num_labels, model.cfg.arm_dim
    tool, objw, bias = np.zeros((L, D)), np.zeros((L, ANCHOR_DIM)), np.zeros((L, D))
    fitted, resid = 0, []
    for label in range(L):
        m = action == label
        if m.sum() < MIN_FRAMES:
            continue
        fitted += 1
        use_obj = bool(valid[m].min() > 0.5)
        for d in range(D):
            parts = [ee[m, d]] + ([obj[m, d]] if use_obj and d < ANCHOR_DIM else []) + [np.ones(m.sum())]
            X = np.stack(parts, axis=1)
            w = _lstsq(X, goal[m, d])
            tool[label, d], bias[label, d] = w[0], w[-1]
            if len(w) == 3:
                objw[label, d] = w[1]
            resid.append(np.abs(goal[m, d] - X @ w).mean())
    with torch.no_grad():
        model.frame_tool.copy_(torch.as_tensor(tool, dtype=model.frame_tool.dtype))
        model.frame_object.copy_(torch.as_tensor(objw, dtype=model.frame_object.dtype))
        model.frame_bias.copy_(torch.as_tensor(bias, dtype=model.frame_bias.dtype))
        for layer in (model.decoder.arm, model.decoder.arm_from_target):
            if layer is not None:
                layer.weight.zero_()
                if layer.bias is not None:
                    layer.bias.zero_()
    return {"frames": int(n), "labels_fitted": fitted, "residual_mae": float(np.mean(resid)) if resid else None}
