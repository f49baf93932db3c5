"""Multiple-hypothesis (MHP) loss of Paxton et al., plus the value and action-prior losses.

Per hypothesis i (per sample):
    c_i = w_image * MAE(image_i) + w_arm * MAE(arm_i) + w_gripper * MAE(gripper_i) + w_label * CE(label_i)
          [+ w_latent * MAE(h'_i, h_goal)   when cfg.w_latent > 0 and target has "h_goal"]
          [+ w_image_change * MAE(image_i) over the pixels that change from start to goal (target "start_image")]
    mhp  = mean_batch( w_min * min_i c_i + w_mean * mean_i c_i )        (0.95 / 0.05: lambda = 0.05)
    value = BCE(V(h), success)                                          on all samples
    prior = CE(p(a|h), action_label)                                    on successful samples only
    locate = CE(first target heatmap, Gaussian at the reference object's pixel)  where ref_valid
    foot = CE(second target heatmap, Gaussian at the pixel of its column's foot)     where ref_valid
    anchor = MAE(object anchor, reference object's centre (m))                  where ref_valid
    yaw = MAE(object yaw head, (cos, sin) of yaw_symmetry x the reference object's yaw)  where ref_valid
    block_yaw = the same at every seen object's true pixel (learned.views)                where blocks_valid
    block_height = mean squared error of the height head at those pixels, in height units (object_height)
    block_anchor = MAE (m) of the anchor at those pixels (object_height)
    confidence = CE(p(i | h, a), MHP winner)
    total = mhp + w_value * value + w_prior * prior + w_locate * locate + w_anchor * anchor
            + w_confidence * confidence + w_yaw * yaw + w_block_yaw * block_yaw + w_foot * foot
            + w_height * (block_height + block_anchor)
With cfg.arm_yaw_period the arm term's last dimension (a folded yaw) is compared modulo that period.

Targets: image (B,3,H,W), arm (B,6), gripper (B,1), label (B,) int (next label), success (B,) float,
action_label (B,) int (the action taken from this state, for the prior); optional h_goal (B,h_dim),
ref_px (B,2) in the soft-argmax's [-1, 1] coordinates, ref_valid (B,) and ref_xyz (B,3)
(learned.views.reference_pixels).
"""
from __future__ import annotations

from typing import Any, Mapping

import torch
import torch.nn.functional as F
from torch import Tensor

from .config import ModelConfig

__all__ = ["hypothesis_costs", "mhp_loss", "locate_loss"]

LOCATE_SIGMA_PX = 1.0  # width of the target distribution around the reference pixel


def locate_loss(logp: Tensor, ref_px: Tensor, valid: Tensor) -> Tensor:
    """Cross-entropy of log-probabilities over an S x S grid (B, S*S) against a Gaussian of
    LOCATE_SIGMA_PX pixels centred on ref_px (B,2, [-1, 1] soft-argmax coordinates); mean over valid."""
    s = int(round(logp.shape[-1] ** 0.5))
    grid = torch.arange(s, device=logp.device, dtype=logp.dtype)
    uv = (ref_px + 1.0) * 0.5 * (s - 1)                              # pixel-index coordinates
    gx = torch.exp(-0.5 * ((grid[None, :] - uv[:, :1]) / LOCATE_SIGMA_PX) ** 2)
    gy = torch.exp(-0.5 * ((grid[None, :] - uv[:, 1:]) / LOCATE_SIGMA_PX) ** 2)
    q = (gy[:, :, None] * gx[:, None, :]).flatten(1)
    q = q / q.sum(-1, keepdim=True).clamp(min=1e-12)
    ce = -(q * logp).sum(-1)
    valid = valid.to(ce.dtype)
    return (ce * valid).sum() / valid.sum().clamp(min=1.0)


CHANGE_THRESHOLD = 0.1  # a pixel "changes" from start to goal when some channel moves by more than this


def changed_pixels(start: Tensor, goal: Tensor) -> Tensor:
    """(B, H, W) float mask of the pixels that differ between two image batches (B, 3, H, W) in [0, 1]."""
    return ((goal - start).abs().amax(1) > CHANGE_THRESHOLD).to(goal.dtype)


def arm_error(pred: Tensor, target: Tensor, yaw_period: float = 0.0) -> Tensor:
    """|pred - target| per pose dimension (..., D); with yaw_period > 0 the last dimension's difference is
    wrapped into [-period/2, period/2) first (a folded yaw: both edges of the fold are one grasp)."""
    diff = pred - target
    if yaw_period > 0:
        last = torch.remainder(diff[..., -1:] + 0.5 * yaw_period, yaw_period) - 0.5 * yaw_period
        diff = torch.cat([diff[..., :-1], last], dim=-1)
    return diff.abs()


def yaw_error(pred: Tensor, yaw: Tensor, symmetry: int) -> Tensor:
    """Mean |(cos, sin) - pred| (...) of yaw-head outputs pred (..., 2) against world yaws (...) (rad)."""
    k = symmetry * yaw.to(pred.dtype)
    return (pred - torch.stack([torch.cos(k), torch.sin(k)], dim=-1)).abs().mean(-1)


def _masked_mean(x: Tensor, mask: Tensor) -> Tensor:
    mask = mask.to(x.dtype)
    return (x * mask).sum() / mask.sum().clamp(min=1.0)


def hypothesis_costs(out: Mapping[str, Any], target: Mapping[str, Tensor], cfg: ModelConfig) -> dict[str, Tensor]:
    """Unweighted per-hypothesis terms, each (B,N), and the weighted cost "total" (B,N)."""
    img = out["image"]                       # (B,N,3,H,W)
    b, n = img.shape[:2]
    terms = {
        "image": (img - target["image"].unsqueeze(1)).abs().flatten(2).mean(-1),
        "arm": arm_error(out["arm"], target["arm"].unsqueeze(1), cfg.arm_yaw_period).mean(-1),
        "gripper": (out["gripper"] - target["gripper"].reshape(b, 1, -1)).abs().mean(-1),
        "label": F.cross_entropy(out["label_logits"].reshape(b * n, -1),
                                 target["label"].long().repeat_interleave(n), reduction="none").view(b, n),
    }
    total = (cfg.w_image * terms["image"] + cfg.w_arm * terms["arm"]
             + cfg.w_gripper * terms["gripper"] + cfg.w_label * terms["label"])
    if cfg.w_image_change > 0 and target.get("start_image") is not None:
        changed = changed_pixels(target["start_image"], target["image"]).unsqueeze(1)   # (B,1,H,W)
        err = (img - target["image"].unsqueeze(1)).abs().mean(2)                        # (B,N,H,W)
        terms["image_change"] = (err * changed).flatten(2).sum(-1) / changed.flatten(2).sum(-1).clamp(min=1.0)
        total = total + cfg.w_image_change * terms["image_change"]
    if cfg.w_latent > 0 and target.get("h_goal") is not None:
        terms["latent"] = (out["h_next"] - target["h_goal"].detach().unsqueeze(1)).abs().mean(-1)
        total = total + cfg.w_latent * terms["latent"]
    terms["total"] = total
    return terms


def mhp_loss(out: Mapping[str, Any], target: Mapping[str, Tensor], cfg: ModelConfig) -> tuple[Tensor, dict[str, Tensor]]:
    """(total loss, parts). parts (detached): image/arm/gripper/label[/latent] = the winning hypothesis'
    unweighted term averaged over the batch; mhp (the min/mean combination), value, prior; winner (B,) long;
    costs (B,N) the weighted per-hypothesis costs; n_success (number of samples the prior was trained on)."""
    terms = hypothesis_costs(out, target, cfg)
    costs = terms["total"]                                   # (B,N)
    min_cost, winner = costs.min(dim=1)
    mhp = (cfg.w_min * min_cost + cfg.w_mean * costs.mean(dim=1)).mean()

    success = target["success"].to(costs.dtype).reshape(-1)
    if "value_logits" in out and out["value_logits"] is not None:
        value = F.binary_cross_entropy_with_logits(out["value_logits"].reshape(-1), success)
    else:
        value = F.binary_cross_entropy(out["value"].reshape(-1).clamp(1e-7, 1 - 1e-7), success)

    mask = (success > 0.5).to(costs.dtype)
    if target.get("prior_valid") is not None:  # a prompted prior: only option starts have candidates
        mask = mask * target["prior_valid"].to(costs.dtype)
    ce = F.cross_entropy(out["prior_logits"], target["action_label"].long(), reduction="none")
    prior = _masked_mean(ce, mask)

    total = mhp + cfg.w_value * value + cfg.w_prior * prior
    locate = None
    if cfg.w_locate > 0 and out.get("locate_logp") is not None and target.get("ref_px") is not None:
        locate = locate_loss(out["locate_logp"], target["ref_px"], target["ref_valid"])
        total = total + cfg.w_locate * locate
    foot = None
    if cfg.w_foot > 0 and out.get("foot_logp") is not None and target.get("ref_foot_px") is not None:
        foot = locate_loss(out["foot_logp"], target["ref_foot_px"], target["ref_valid"])
        total = total + cfg.w_foot * foot
    anchor = None
    if cfg.w_anchor > 0 and out.get("anchor") is not None and target.get("ref_xyz") is not None:
        anchor = _masked_mean((out["anchor"] - target["ref_xyz"]).abs().mean(-1), target["ref_valid"])
        total = total + cfg.w_anchor * anchor
    yaw = None
    if cfg.w_yaw > 0 and out.get("yaw") is not None and target.get("ref_yaw") is not None:
        yaw = _masked_mean(yaw_error(out["yaw"], target["ref_yaw"], cfg.yaw_symmetry), target["ref_valid"])
        total = total + cfg.w_yaw * yaw
    block_yaw = None
    if cfg.w_block_yaw > 0 and out.get("blocks_yaw") is not None and target.get("blocks_yaw") is not None:
        block_yaw = _masked_mean(yaw_error(out["blocks_yaw"], target["blocks_yaw"], cfg.yaw_symmetry),
                                 target["blocks_valid"])
        total = total + cfg.w_block_yaw * block_yaw
    block_height = block_anchor = None
    if cfg.w_height > 0 and out.get("blocks_height") is not None and target.get("blocks_xyz") is not None:
        xyz, valid = target["blocks_xyz"], target["blocks_valid"]
        # squared, in height units: an L1 term let the few raised blocks be outvoted by the many on the table
        # (the head read every block at table height, the constant that minimises it)
        block_height = _masked_mean(((out["blocks_height"] - xyz[..., 2]) / cfg.height_unit) ** 2, valid)
        block_anchor = _masked_mean((out["blocks_anchor"] - xyz).abs().mean(-1), valid)
        total = total + cfg.w_height * (block_height + block_anchor)
    confidence = None
    if cfg.w_confidence > 0 and out.get("confidence_logits") is not None:
        confidence = F.cross_entropy(out["confidence_logits"], winner.detach())
        total = total + cfg.w_confidence * confidence
    rows = torch.arange(costs.shape[0], device=costs.device)
    parts: dict[str, Tensor] = {k: v[rows, winner].mean().detach() for k, v in terms.items() if k != "total"}
    parts.update(mhp=mhp.detach(), value=value.detach(), prior=prior.detach(), winner=winner.detach(),
                 costs=costs.detach(), n_success=mask.sum().detach())
    if locate is not None:
        parts["locate"] = locate.detach()
    if anchor is not None:
        parts["anchor"] = anchor.detach()
    if confidence is not None:
        parts["confidence"] = confidence.detach()
    if yaw is not None:
        parts["yaw"] = yaw.detach()
    if block_yaw is not None:
        parts["block_yaw"] = block_yaw.detach()
    if foot is not None:
        parts["foot"] = foot.detach()
    if block_height is not None:
        parts.update(block_height=block_height.detach(), block_anchor=block_anchor.detach())
    return total, parts
