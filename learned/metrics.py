"""Evaluation metrics of the goal predictor, in numpy: ROC AUC by ranks, pose errors with the grasp symmetry.

* :func:`roc_auc` -- the Mann-Whitney statistic from average ranks (ties count one half), no sklearn.
* :func:`position_error` -- Euclidean distance of the encoded xyz (metres).
* :func:`orientation_error_deg` -- the angle between the decoded tool rotations, minimised over the
  half-turn symmetry of a parallel-jaw grasp: a turn by pi about the tool's approach axis
  (``R_true @ Rz(pi)``, tool frame) and the yaw fold of :func:`learned.pose.encode_pose`
  (``Rz(pi) @ R_true``, world frame; the two coincide for a top-down tool), and their composition.
  The encoding cannot tell the folded orientations apart, and the flipped jaws grasp the same faces,
  so none of these is an error.
* :func:`hypothesis_errors` -- the per-sample, per-hypothesis errors of one batch of network outputs.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from .pose import GRIPPER_MAX, YAW_PERIOD, decode_pose

__all__ = ["rankdata", "roc_auc", "position_error", "rotation_angle_deg", "orientation_error_deg",
           "hypothesis_errors", "RZ_PI"]

RZ_PI = np.diag([-1.0, -1.0, 1.0])


def _rz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


_SYMMETRY = [_rz(k * YAW_PERIOD) for k in range(int(round(2 * np.pi / YAW_PERIOD)))]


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


def position_error(pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    """Distance (m) between the xyz (first 3 entries) of encoded poses; broadcasts over leading dims."""
    return np.linalg.norm(np.asarray(pred, float)[..., :3] - np.asarray(true, float)[..., :3], axis=-1)


def rotation_angle_deg(R: np.ndarray) -> float:
    """The rotation angle (deg, in [0, 180]) of a 3x3 rotation matrix."""
    c = (np.trace(R) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def orientation_error_deg(pred: np.ndarray, true: np.ndarray) -> float:
    """Angle (deg) between the tool rotations of two encoded poses, modulo the grasp's symmetry
    (turns by YAW_PERIOD about the tool axis, on either side: the encoding folds them away)."""
    Rp = decode_pose(pred)[:3, :3]
    Rt = decode_pose(true)[:3, :3]
    return min(rotation_angle_deg(Rp.T @ a @ Rt @ b) for a in _SYMMETRY for b in _SYMMETRY)


def hypothesis_errors(out: Mapping[str, np.ndarray], target: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-sample, per-hypothesis errors of one batch (numpy arrays).

    out: image (B,N,3,S,S), arm (B,N,6), gripper (B,N,1), label_logits (B,N,L).
    target: goal_image (B,3,S,S), goal_arm (B,6), goal_gripper (B,1), next_label (B,).
    Returns image_mae, pos_err_m, ori_err_deg, gripper_err (in [0,1] units: opening / GRIPPER_MAX),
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


GRIPPER_MM = GRIPPER_MAX * 1000.0  # a gripper error of 1.0 in network units, in millimetres
