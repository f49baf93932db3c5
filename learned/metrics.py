"""Evaluation metrics of the goal predictor, in numpy: ROC AUC by ranks, per-hypothesis pose errors.

* :func:`roc_auc` -- the Mann-Whitney statistic from average ranks (ties count one half), no sklearn.
* :func:`reliability_bins` / :func:`expected_calibration_error` -- how well predicted probabilities
  match observed frequencies (equal-width bins; ECE = the count-weighted mean gap per bin).
* :func:`position_error` -- Euclidean distance of the encoded xyz (metres).
* :func:`hypothesis_errors` -- the per-sample, per-hypothesis errors of one batch of network outputs;
  orientation errors come from the dataset domain's `LearnedHooks.orientation_error_deg` (each domain
  knows its encoding and which orientations count as the same goal).
"""
from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

__all__ = ["rankdata", "roc_auc", "reliability_bins", "expected_calibration_error", "position_error",
           "rotation_angle_deg", "hypothesis_errors"]

CALIBRATION_BINS = 10


def rankdata(x: np.ndarray) -> np.ndarray:
    """1-based ranks of x, ties given their average rank (like scipy.stats.rankdata's default)."""
    x = np.asarray(x, float).ravel()
    order = np.argsort(x, kind="mergesort")
    xs = x[order]
    ranks = np.empty(len(x), float)
    # boundaries of runs of equal values
    starts = np.r_[0, np.nonzero(np.diff(xs))[0] + 1]
    ends = np.r_[starts[1:], len(x)]
    for s, e in zip(starts, ends):
        ranks[order[s:e]] = 0.5 * (s + 1 + e)  # mean of ranks s+1 .. e
    return ranks


def roc_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve of `scores` for binary `labels` (nan when only one class is present).

    AUC = (sum of the positives' ranks - n_pos (n_pos + 1) / 2) / (n_pos n_neg): the probability that a
    random positive scores above a random negative, ties counting one half.
    """
    scores = np.asarray(scores, float).ravel()
    pos = np.asarray(labels).ravel() > 0.5
    n_pos, n_neg = int(pos.sum()), int((~pos).sum())
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    r = rankdata(scores)
    return float((r[pos].sum() - n_pos * (n_pos + 1) / 2.0) / (n_pos * n_neg))


def reliability_bins(probs: np.ndarray, labels: np.ndarray, n_bins: int = CALIBRATION_BINS) -> list[dict]:
    """Per equal-width bin of [0, 1] (a probability of 1 falls in the last): its bounds, the number of
    predictions in it, their mean and the observed frequency of positives (None in an empty bin)."""
    p = np.clip(np.asarray(probs, float).ravel(), 0.0, 1.0)
    y = (np.asarray(labels).ravel() > 0.5).astype(float)
    which = np.minimum((p * n_bins).astype(int), n_bins - 1)
    out = []
    for b in range(n_bins):
        inside = which == b
        n = int(inside.sum())
        out.append({"lo": b / n_bins, "hi": (b + 1) / n_bins, "count": n,
                    "mean_prob": float(p[inside].mean()) if n else None,
                    "frequency": float(y[inside].mean()) if n else None})
    return out


def expected_calibration_error(probs: np.ndarray, labels: np.ndarray, n_bins: int = CALIBRATION_BINS) -> float:
    """Expected calibration error: sum over bins of (share of predictions in the bin) x |mean predicted
    probability - observed frequency| (nan without predictions)."""
    bins = reliability_bins(probs, labels, n_bins)
    total = sum(b["count"] for b in bins)
    if total == 0:
        return float("nan")
    return float(sum(b["count"] * abs(b["mean_prob"] - b["frequency"]) for b in bins if b["count"]) / total)


def position_error(pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    """Distance (m) between the xyz (first 3 entries) of encoded poses; broadcasts over leading dims."""
    return np.linalg.norm(np.asarray(pred, float)[..., :3] - np.asarray(true, float)[..., :3], axis=-1)


def rotation_angle_deg(R: np.ndarray) -> float:
    """The rotation angle (deg, in [0, 180]) of a 3x3 rotation matrix."""
    c = (np.trace(R) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def hypothesis_errors(out: Mapping[str, np.ndarray], target: Mapping[str, np.ndarray],
                      orientation_error_deg: Callable[[np.ndarray, np.ndarray], float]) -> dict[str, np.ndarray]:
    """Per-sample, per-hypothesis errors of one batch (numpy arrays).

    out: image (B,N,3,S,S), arm (B,N,6), gripper (B,N,1), label_logits (B,N,L).
    target: goal_image (B,3,S,S), goal_arm (B,6), goal_gripper (B,1), next_label (B,).
    Returns image_mae, pos_err_m, ori_err_deg, gripper_err (in [0,1] units: opening / the domain's gripper_max),
    label_correct -- each (B,N).
    """
    img, arm = np.asarray(out["image"]), np.asarray(out["arm"])
    b, n = arm.shape[:2]
    image_mae = np.abs(img - np.asarray(target["goal_image"])[:, None]).reshape(b, n, -1).mean(-1)
    true_arm = np.asarray(target["goal_arm"])
    pos = position_error(arm, true_arm[:, None])
    ori = np.array([[orientation_error_deg(arm[i, j], true_arm[i]) for j in range(n)] for i in range(b)]).reshape(b, n)
    grip = np.abs(np.asarray(out["gripper"])[..., 0] - np.asarray(target["goal_gripper"]).reshape(b, 1))
    label = np.asarray(out["label_logits"]).argmax(-1) == np.asarray(target["next_label"]).reshape(b, 1)
    return {"image_mae": image_mae, "pos_err_m": pos, "ori_err_deg": ori, "gripper_err": grip,
            "label_correct": label}
