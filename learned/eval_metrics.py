"""The metrics of learned.evaluate: their table (name -> description, direction, range) and how the
per-frame arrays of a held-out pass are summarized into them."""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from tamp.datagen.layouts import dataset_problem, shares_layout, training_layouts
from tamp.datagen.store import Dataset
from tamp.problem import problem_from_dict
from tamp.yaml_read import read_yaml

from .metrics import expected_calibration_error, reliability_bins, roc_auc

RAISED_PX = 1.5  # an object whose pixel is this far from its column's foot stands on another one
RAISED_METRICS = {"raised_frames", "raised_pos_err_cm_median", "raised_anchor_err_cm_median"}  # only where there are such frames

HEAD_METRICS = {"object_yaw_err_deg_median", "start_object_yaw_err_deg_median"}  # reported only for a model with that head (cfg.object_yaw)

# name -> (description, lower is better?, (lo, hi) range)
METRICS: dict[str, tuple[str, bool | None, tuple[float, float]]] = {
    "image_mae_best": ("image MAE, best hypothesis", True, (0.0, 1.0)),
    "image_mae_mean": ("image MAE, mean over hypotheses", True, (0.0, 1.0)),
    "pos_err_cm_median": ("ee position error, best of N, median (cm)", True, (0.0, math.inf)),
    "pos_err_cm_mean": ("ee position error, best of N, mean (cm)", True, (0.0, math.inf)),
    "ori_err_deg_median": ("ee orientation error, best of N, median (deg)", True, (0.0, 180.0)),
    "ori_err_deg_mean": ("ee orientation error, best of N, mean (deg)", True, (0.0, 180.0)),
    "gripper_err": ("gripper error, best of N (0-1 units)", True, (0.0, 1.0)),
    "gripper_err_mm": ("gripper error, best of N (mm)", True, (0.0, math.inf)),
    "winner_image_mae": ("image MAE of the MHP winner", True, (0.0, 1.0)),
    "winner_pos_err_cm_median": ("ee position error of the MHP winner, median (cm)", True, (0.0, math.inf)),
    "winner_ori_err_deg_median": ("ee orientation error of the MHP winner, median (deg)", True, (0.0, 180.0)),
    "label_acc_best": ("next-label accuracy, MHP winner", False, (0.0, 1.0)),
    "label_acc_h0": ("next-label accuracy, hypothesis 0", False, (0.0, 1.0)),
    "value_acc": ("V(h) accuracy vs trial success (threshold 0.5)", False, (0.0, 1.0)),
    "value_auc": ("V(h) ROC AUC vs trial success", False, (0.0, 1.0)),
    "value_ece": ("V(h) expected calibration error vs trial success (10 bins)", True, (0.0, 1.0)),
    "prior_top1": ("p(a|h) top-1 accuracy, successful trials", False, (0.0, 1.0)),
    "coverage_2cm": ("share of goals with a hypothesis within 2 cm", False, (0.0, 1.0)),
    "start_pos_err_cm_median": ("option-start goals (what a planner asks for): position error, best of N, "
                                "median (cm)", True, (0.0, math.inf)),
    "start_coverage_2cm": ("option-start goals: share with a hypothesis within 2 cm", False, (0.0, 1.0)),
    "locate_err_px_median": ("action's object located by the first target heatmap: error, median (px)", True,
                             (0.0, math.inf)),
    "anchor_err_cm_median": ("action's object's world position read off the image (anchor): error, median (cm)",
                             True, (0.0, math.inf)),
    "hypothesis_spread_cm_median": ("largest distance between two hypotheses' tool positions, median (cm)", None,
                                    (0.0, math.inf)),
    "start_hypothesis_spread_cm_median": ("the same on option-start goals (cm)", None, (0.0, math.inf)),
    "object_yaw_err_deg_median": ("action's object's yaw read off the image (object-yaw head): error modulo its "
                                  "symmetry, median (deg)", True, (0.0, 180.0)),
    "raised_frames": ("held-out frames whose object stands on another one (its pixel off its column's foot)", None,
                      (0.0, math.inf)),
    "raised_pos_err_cm_median": ("ee position error, best of N, median, on those frames (cm)", True, (0.0, math.inf)),
    "raised_anchor_err_cm_median": ("the anchor's error on those frames, median (cm)", True, (0.0, math.inf)),
    "start_object_yaw_err_deg_median": ("the same on option-start frames (the block alone on the table: no "
                                        "aligned gripper to read it off) (deg)", True, (0.0, 180.0)),
    "image_change_mae_best": ("image MAE on the pixels that change from start to goal, best hypothesis", True,
                              (0.0, 1.0)),
    "image_change_mae_copy": ("the same for a copy of the start image (the baseline)", True, (0.0, 1.0)),
    "image_change_ratio": ("changed-pixel MAE, best hypothesis / copy of the start image (< 1: imagines the change)",
                           True, (0.0, math.inf)),
    "heldout_trials_sharing_a_layout": ("held-out trials whose world shares its layout (every object on the same "
                                        "spot, within 3 cm) with a training world", None, (0.0, math.inf)),
    "layout_disjoint_pos_err_cm_median": ("ee position error, best of N, median, on the layout-disjoint held-out "
                                          "trials only (cm)", True, (0.0, math.inf)),
}


def layout_metrics(ds: Dataset, trial_seed: np.ndarray, pos_err_cm: np.ndarray) -> dict[str, Any]:
    """How many held-out trials share a training world's layout (unseen-ness by content, not by seed),
    and the position error on the others; Nones when the dataset's problem file or layout is not at hand."""
    try:
        names, train, _ = training_layouts(ds, heldout=np.unique(trial_seed))
        source = str(dataset_problem(ds))
        data = read_yaml(source)
        shared = {int(s) for s in np.unique(trial_seed)
                  if shares_layout(problem_from_dict(data, source, int(s)), names, train)}
    except (KeyError, OSError, ValueError):
        return {"heldout_trials_sharing_a_layout": None, "layout_disjoint_pos_err_cm_median": None}
    keep = ~np.isin(trial_seed, list(shared))
    return {"heldout_trials_sharing_a_layout": len(shared),
            "layout_disjoint_pos_err_cm_median": float(np.median(pos_err_cm[keep])) if keep.any() else None}


def option_start_labels(vocab: Sequence[str]) -> set[int]:
    """Indices of each option's first sub-action (the first label of every "head:" prefix, in
    vocabulary order): the goals a planner asks the sampler for."""
    seen: set[str] = set()
    out: set[int] = set()
    for i, label in enumerate(vocab):
        head = label.split(":", 1)[0]
        if ":" in label and head not in seen:
            seen.add(head)
            out.add(i)
    return out


def yaw_errors(out: dict, b: dict, cfg) -> np.ndarray:
    """The object-yaw head's error (deg, modulo the object's symmetry) per frame; NaN without the head."""
    bs = b["image"].shape[0]
    if out.get("yaw") is None or "ref_yaw" not in b:
        return np.full(bs, np.nan)
    c, s = out["yaw"].float().cpu().numpy().T
    k = cfg.yaw_symmetry
    d = (np.arctan2(s, c) - k * b["ref_yaw"].numpy() + np.pi) % (2 * np.pi) - np.pi
    return np.where(b["ref_valid"].numpy() > 0.5, np.degrees(np.abs(d)) / k, np.nan)


def _finite(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(float(x)) else None


def summarize(acc: dict[str, np.ndarray], n_hypotheses: int, gripper_max_m: float = 1.0) -> dict[str, Any]:
    """Metrics from the per-sample arrays gathered over the held-out batches (`gripper_max_m`: the
    domain's gripper opening that encodes as 1, for the error in mm)."""
    img, pos, ori, grip = acc["image_mae"], acc["pos_err_m"] * 100.0, acc["ori_err_deg"], acc["gripper_err"]
    win = acc["winner"]
    rows = np.arange(len(win))
    pos_best, ori_best = pos.min(1), ori.min(1)
    success = acc["success"] > 0.5
    value = acc["value"]
    m: dict[str, Any] = {
        "image_mae_best": img.min(1).mean(), "image_mae_mean": img.mean(),
        "pos_err_cm_median": np.median(pos_best), "pos_err_cm_mean": pos_best.mean(),
        "ori_err_deg_median": np.median(ori_best), "ori_err_deg_mean": ori_best.mean(),
        "gripper_err": grip.min(1).mean(), "gripper_err_mm": grip.min(1).mean() * gripper_max_m * 1000.0,
        "winner_image_mae": img[rows, win].mean(),
        "winner_pos_err_cm_median": np.median(pos[rows, win]),
        "winner_ori_err_deg_median": np.median(ori[rows, win]),
        "label_acc_best": acc["label_correct"][rows, win].mean(),
        "label_acc_h0": acc["label_correct"][:, 0].mean(),
        "value_acc": ((value >= 0.5) == success).mean(),
        "value_auc": roc_auc(value, success),
        "value_ece": expected_calibration_error(value, success),
        "prior_top1": np.nanmean(acc["prior_correct"]) if np.isfinite(acc["prior_correct"]).any() else math.nan,
        "coverage_2cm": (pos_best < 2.0).mean(),
    }
    start = acc.get("option_start")
    if start is not None and start.any():
        m["start_pos_err_cm_median"] = np.median(pos_best[start])
        m["start_coverage_2cm"] = (pos_best[start] < 2.0).mean()
    located = acc.get("locate_err_px")
    if located is not None and np.isfinite(located).any():
        m["locate_err_px_median"] = np.nanmedian(located)
    spread = acc.get("spread_cm")
    if spread is not None:
        m["hypothesis_spread_cm_median"] = np.median(spread)
        if start is not None and start.any():
            m["start_hypothesis_spread_cm_median"] = np.median(spread[start])
    yaw = acc.get("yaw_err_deg")
    if yaw is not None and np.isfinite(yaw).any():
        m["object_yaw_err_deg_median"] = np.nanmedian(yaw)
        if start is not None and np.isfinite(yaw[start]).any():
            m["start_object_yaw_err_deg_median"] = np.nanmedian(yaw[start])
    change, copy = acc.get("change_mae"), acc.get("change_mae_copy")
    if change is not None and copy is not None:
        m["image_change_mae_best"] = np.nanmean(change.min(1))
        m["image_change_mae_copy"] = np.nanmean(copy)
        m["image_change_ratio"] = m["image_change_mae_best"] / max(m["image_change_mae_copy"], 1e-9)
    anchored = acc.get("anchor_err_cm")
    if anchored is not None and np.isfinite(anchored).any():
        m["anchor_err_cm_median"] = np.nanmedian(anchored)
    raised = acc.get("raised")
    if raised is not None and raised.any():
        m["raised_frames"] = int(raised.sum())
        m["raised_pos_err_cm_median"] = np.median(pos_best[raised])
        if anchored is not None and np.isfinite(anchored[raised]).any():
            m["raised_anchor_err_cm_median"] = np.nanmedian(anchored[raised])
    out: dict[str, Any] = {k: _finite(v) for k, v in m.items()}
    out["value_reliability"] = reliability_bins(value, success)
    out["winner_share"] = (np.bincount(win, minlength=n_hypotheses) / max(len(win), 1)).round(4).tolist()
    out["n_samples"] = int(len(win))
    out["n_trials"] = int(len(np.unique(acc["trial_seed"])))
    out["n_success_samples"] = int(success.sum())
    out["success_rate"] = _finite(success.mean())
    return out
