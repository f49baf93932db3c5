"""The per-label frame of the goal pose: a least-squares fit, from the training frames, of each
label's goal on the tool pose and the position of the label's object.

Most sub-actions are exact functions of one of the two ("5 cm above the block", "5 cm up from
here"); a network that must rediscover them through sigmoid gates or its own regression stays
centimetres off for thousands of steps. With the fit in place (GoalPredictor.frame) the network
predicts only the residual: the choices (grasp yaw) and what the fit cannot explain.

A periodic yaw (cfg.arm_yaw_period: a grasp yaw folded by the object's symmetry) is not fitted by least
squares, whose residual would jump at the fold's edges: each label's yaw is the tool's, the object's (as
the yaw head reads it, with either sign) or none, plus a constant, whichever leaves the smallest wrapped
residual.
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


def _wrap(x: np.ndarray, period: float) -> np.ndarray:
    return np.remainder(x + 0.5 * period, period) - 0.5 * period


def fit_periodic(goal: np.ndarray, tool: np.ndarray, obj: np.ndarray | None, period: float) -> tuple[float, float, float, float]:
    """(w_tool, w_object, bias, mean wrapped residual) of goal ~ w_tool * tool + w_object * obj + bias modulo
    `period`, w_tool in {0, 1} and w_object in {-1, 0, 1} (obj None: 0), the bias the residual's circular mean."""
    best = (0.0, 0.0, 0.0, np.inf)
    for wt, wo in [(1.0, 0.0), (0.0, 0.0)] + ([(0.0, 1.0), (0.0, -1.0)] if obj is not None else []):
        r = goal - wt * tool - (wo * obj if wo else 0.0)
        angle = 2 * np.pi * r / period
        bias = period / (2 * np.pi) * float(np.arctan2(np.sin(angle).mean(), np.cos(angle).mean()))
        resid = float(np.abs(_wrap(r - bias, period)).mean())
        if resid < best[3]:
            best = (wt, wo, bias, resid)
    return best


def fit_frames(model: GoalPredictor, batches: Iterable[Mapping[str, torch.Tensor]], max_frames: int = 20000) -> dict:
    """Fit model.frame_* from batches holding ee, goal_arm, action, ref_xyz and ref_valid (and ref_yaw for
    a yaw frame); zero the decoder's pose outputs so the network's residual starts at nought. Returns a
    summary for logs."""
    period = model.cfg.arm_yaw_period
    yaw_frame = hasattr(model, "frame_yaw")
    keys = ("ee", "goal_arm", "action", "ref_xyz", "ref_valid") + (("ref_yaw",) if yaw_frame else ())
    cols: dict[str, list[np.ndarray]] = {k: [] for k in keys}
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
    obj_yaw = None  # the object's yaw in the encoding's units (rad / pi), folded as the yaw head reads it
    if yaw_frame:
        s, yaw = model.cfg.yaw_symmetry, np.concatenate(cols["ref_yaw"])
        obj_yaw = np.arctan2(np.sin(s * yaw), np.cos(s * yaw)) / (s * np.pi)
    L, D = model.cfg.num_labels, model.cfg.arm_dim
    tool, objw, bias = np.zeros((L, D)), np.zeros((L, ANCHOR_DIM)), np.zeros((L, D))
    yaww = np.zeros(L)
    fitted, resid = 0, []
    for label in range(L):
        m = action == label
        if m.sum() < MIN_FRAMES:
            continue
        fitted += 1
        use_obj = bool(valid[m].min() > 0.5)
        for d in range(D):
            if period > 0 and d == D - 1:
                oy = obj_yaw[m] if obj_yaw is not None and use_obj else None
                tool[label, d], yaww[label], bias[label, d], r = fit_periodic(goal[m, d], ee[m, d], oy, period)
                resid.append(r)
                continue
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
        if yaw_frame:
            model.frame_yaw.copy_(torch.as_tensor(yaww, dtype=model.frame_yaw.dtype))
        for layer in (model.decoder.arm, model.decoder.arm_from_target):
            if layer is not None:
                layer.weight.zero_()
                if layer.bias is not None:
                    layer.bias.zero_()
    return {"frames": int(n), "labels_fitted": fitted, "residual_mae": float(np.mean(resid)) if resid else None,
            **({"labels_yaw_from_object": int(np.count_nonzero(yaww))} if yaw_frame else {})}
