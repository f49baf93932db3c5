"""The goal-prediction network of Paxton et al. (encoder -> N_H transforms -> shared decoder).

    image (B,3,S,S) --conv--> [tile Dense(ee,gripper)] --conv--> f_S  -- stride 2 --> f_S/2
        -- stride 2 --> [tile one-hot(prev_label)] --conv--> f_S/4 --conv--> spatial soft-argmax --> h
    h_i' = T_i(h, z, one-hot(action))            i = 1..N_H, z ~ U(0,1)^noise_dim
    decoder(h_i', skips f_S/4, f_S/2, f_S) --> goal image, arm (xyz, rpy/pi), gripper, next-label logits
    V(h) (sigmoid), p(a|h) (logits) on the current state; V(h_i') = value of an imagined goal state.

The transforms output a vector in the encoder's h-space (by default residually, h' = h + delta), so the
same value head can score current (encoded) and imagined (transformed) states, as in Paxton et al.'s
"Visual Robot Task Planning". ``loss.mhp_loss`` can additionally tie h_i' to the encoding of the true
goal observation (``cfg.w_latent`` with ``target["h_goal"]``, e.g. from :meth:`GoalPredictor.encode`).

All sizes come from :class:`learned.config.ModelConfig`; the layers are learned.layers. This module puts
them together and writes / reads the model file (save_checkpoint / load_checkpoint).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, BinaryIO

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from tamp.types import CameraSpec

from .camera_ray import CameraRay
from .config import ModelConfig, get_config
from .layers import Decoder, Encoder, ObjectHeight, ObjectYaw, TargetLocator, Transform, mlp_head

# Inference at rest levels (`GoalPredictor.imagine` with `levels`): a located object's height is read as the
# LEVEL_CHOICES levels nearest the height head's reading, each weighted by a Gaussian of LEVEL_SIGMA_M around it.
# The head reads blocks on the table and one block up within a few mm, blocks higher up by up to a level low
# (rare in the training data).
LEVEL_CHOICES = 2
LEVEL_SIGMA_M = 0.02
# Inference, camera-anchored models: a place's target is never the block in the hand, yet a heatmap may peak on it
# (measured on held-out stack_random: the top place hypotheses onto a block one level up located the held block).
# Pixels whose rays pass this close to an excluded point (`imagine(exclude=)`) are no mode of the object.
EXCLUDE_RADIUS_M = 0.04
ANCHOR_DIM = 3  # the object anchor is a position: the first three pose dimensions (x, y, z)

__all__ = ["GoalPredictor", "save_checkpoint", "load_checkpoint", "count_parameters"]


class GoalPredictor(nn.Module):
    """Encoder + N_H transforms + shared decoder + value V(h) and action prior p(a|h).

    forward(image (B,3,S,S) in [0,1], ee (B,6) xyz and rpy/pi, gripper (B,1) in [0,1],
            prev_label (B,) int, action (B,) int, noise=None) -> dict with
        image (B,N,3,S,S), arm (B,N,6), gripper (B,N,1), label_logits (B,N,L),
        value (B,) = V(h) in (0,1), value_logits (B,), prior_logits (B,L), h (B,h_dim),
        h_next (B,N,h_dim), value_next (B,N) = V(h'_i), value_next_logits (B,N),
        noise (B,noise_dim) or (B,N,noise_dim): the z used (None when noise_dim == 0),
        target (B,2K) the action's target keypoints and locate_logp (B,S*S) the first target
        heatmap's log-probabilities (both None without target keypoints), anchor (B,3) the
        object's position read off them (None without cfg.object_anchor), confidence_logits (B,N)
        which hypothesis is likely right (None without cfg.hypothesis_confidence).

    ``noise``: None samples z ~ U(0,1) with torch's global RNG; otherwise a tensor of shape
    (noise_dim,), (B, noise_dim) (shared by all transforms, as in the paper) or (B, N, noise_dim)
    (one per hypothesis). Pass fixed noise (e.g. ``torch.full(..., 0.5)``) for deterministic eval.
    """

    def __init__(self, cfg: ModelConfig | None = None):
        super().__init__()
        self.cfg = cfg = cfg if cfg is not None else get_config()
        self.encoder = Encoder(cfg)
        self.transforms = nn.ModuleList([Transform(cfg) for _ in range(cfg.n_hypotheses)])
        self.locator = TargetLocator(cfg) if cfg.target_keypoints else None
        # world position of the action's object, read off its target keypoints
        # (with object_height: its x, y read off the first keypoint's pixel and the object's height there, its z
        # that height)
        # (with camera_anchor: the camera's ray through that pixel at that height; no head)
        if cfg.camera_anchor and not cfg.camera:
            raise ValueError("camera_anchor needs the config's camera (training sets it from the dataset's)")
        self.camera_ray = CameraRay(CameraSpec.from_fields(cfg.camera)) if cfg.camera_anchor else None
        anchor_in, anchor_out = (3, 2) if cfg.object_height else (2 * cfg.target_keypoints, ANCHOR_DIM)
        self.anchor = (mlp_head(anchor_in, cfg.head_dim, anchor_out) if cfg.object_anchor and not cfg.camera_anchor
                       else None)
        self.object_yaw = ObjectYaw(cfg) if cfg.object_yaw else None
        self.object_height = ObjectHeight(cfg) if cfg.object_height else None
        self.decoder = Decoder(cfg)
        self.value_head = mlp_head(cfg.h_dim + cfg.goal_dim, cfg.head_dim, 1)
        if cfg.prompt_dim:  # one logit per concrete option: (h, goal, role, prompt, the option's goal features)
            self.prior_head = mlp_head(cfg.h_dim + cfg.goal_dim + cfg.num_labels + cfg.prompt_dim + cfg.option_goal_dim,
                                       cfg.head_dim, 1)
        else:
            self.prior_head = mlp_head(cfg.h_dim, cfg.head_dim, cfg.num_labels)
        if cfg.frame_fit:  # per label: goal = w_tool * tool pose + w_object * object position + bias
            self.register_buffer("frame_tool", torch.zeros(cfg.num_labels, cfg.arm_dim))
            self.register_buffer("frame_object", torch.zeros(cfg.num_labels, ANCHOR_DIM))
            self.register_buffer("frame_bias", torch.zeros(cfg.num_labels, cfg.arm_dim))
            if cfg.object_yaw and cfg.arm_yaw_period > 0:  # per label: the object's yaw's weight on the pose's yaw
                self.register_buffer("frame_yaw", torch.zeros(cfg.num_labels))
        self.confidence_head = (mlp_head(cfg.h_dim + cfg.num_labels + cfg.prompt_dim, cfg.head_dim, cfg.n_hypotheses)
                                if cfg.hypothesis_confidence else None)

    # ---- pieces, usable separately by a planner -------------------------------------------------
    def one_hot(self, labels: Tensor) -> Tensor:
        return F.one_hot(labels.long(), self.cfg.num_labels).to(self.decoder.to_rgb.weight.dtype)

    def action_code(self, action: Tensor, prompt: Tensor | None = None) -> Tensor:
        """What the transforms and heads read of actions (any shape, e.g. (B,) or (B, C)): one-hot(label),
        and in a prompted model its prompt (the same shape plus prompt_dim, or one row shared by all)."""
        a = self.one_hot(action)
        if not self.cfg.prompt_dim:
            return a
        if prompt is None:
            raise ValueError("this model is prompted: pass the actions' prompts (B, prompt_dim)")
        return torch.cat([a, prompt.to(a.dtype).expand(*a.shape[:-1], -1)], dim=-1)

    def _with_goal(self, h: Tensor, goal: Tensor | None) -> Tensor:
        """h (..., h_dim) with the goal code (B, goal_dim) appended, for a goal-conditioned model."""
        if not self.cfg.goal_dim:
            return h
        if goal is None:
            raise ValueError("this model's value reads the goal: pass its goal code (B, goal_dim)")
        g = goal.to(h.dtype)
        while g.dim() < h.dim():
            g = g.unsqueeze(1)
        return torch.cat([h, g.expand(*h.shape[:-1], g.shape[-1])], dim=-1)

    def encode(self, image: Tensor, ee: Tensor, gripper: Tensor, prev_label: Tensor) -> tuple[Tensor, list[Tensor]]:
        """h (B,h_dim) and the skip maps [f_S/4, f_S/2, f_S]."""
        return self.encoder(image, torch.cat([ee, gripper], dim=-1), self.one_hot(prev_label))

    def sample_noise(self, batch: int, device: torch.device | str | None = None,
                     generator: torch.Generator | None = None) -> Tensor | None:
        if self.cfg.noise_dim == 0:
            return None
        device = device if device is not None else self.decoder.to_rgb.weight.device
        return torch.rand(batch, self.cfg.noise_dim, device=device, generator=generator)

    def _noise_per_hypothesis(self, noise: Tensor | None, b: int, device: torch.device) -> Tensor | None:
        n, d = self.cfg.n_hypotheses, self.cfg.noise_dim
        if d == 0:
            if noise is not None and noise.numel() > 0:
                raise ValueError("noise given but cfg.noise_dim == 0")
            return None
        if noise is None:
            noise = self.sample_noise(b, device)
        if noise.shape[-1] != d:
            raise ValueError(f"noise last dim {noise.shape[-1]} != noise_dim {d}")
        if noise.dim() == 1:
            noise = noise.expand(b, d)
        if noise.dim() == 2:
            noise = noise[:, None, :].expand(b, n, d)
        if noise.shape != (b, n, d):
            raise ValueError(f"noise shape {tuple(noise.shape)} not broadcastable to {(b, n, d)}")
        return noise

    def locate(self, f_full: Tensor | None, action: Tensor, logp: bool = True,
               prompt: Tensor | None = None) -> tuple[Tensor | None, Tensor | None]:
        """Where the action's object is: (2K target coordinates, the first two heatmaps' log-probabilities
        (B, min(K, 2), H*W), None with logp=False), or (None, None) for a model without target keypoints."""
        if self.locator is None:
            return None, None
        if f_full is None:
            raise ValueError("this model locates the action's object: pass f_full (encode()'s last skip map)")
        return self.locator(f_full, action, logp, prompt)

    def transform(self, h: Tensor, action: Tensor, noise: Tensor | None = None,
                  f_full: Tensor | None = None, target: Tensor | None = None, prompt: Tensor | None = None) -> Tensor:
        """h' (B,N,h_dim) for all N_H transforms, conditioned on the action to imagine (and, with
        target keypoints, on where its object is: `target` from :meth:`locate`, else located in the
        full-resolution features f_full)."""
        a = self.action_code(action, prompt)
        z = self._noise_per_hypothesis(noise, h.shape[0], h.device)
        if target is None:
            target, _ = self.locate(f_full, action, prompt=prompt)
        return torch.stack([t(h, None if z is None else z[:, i], a, target) for i, t in enumerate(self.transforms)],
                           dim=1)

    def decode(self, h_next: Tensor, skips: list[Tensor], target: Tensor | None = None) -> dict[str, Tensor]:
        """Goal image/arm/gripper/next-label logits for h' (B,N,h_dim) with the current skip maps
        (and the target keypoints, for a model with cfg.target_to_heads)."""
        return self.decoder(h_next, skips, target)

    def value_logits(self, h: Tensor, goal: Tensor | None = None) -> Tensor:
        """Logit of V for any (..., h_dim) state, encoded or imagined -> (...) (and the goal's code (B, goal_dim)
        for a goal-conditioned model)."""
        return self.value_head(self._with_goal(h, goal)).squeeze(-1)

    def value(self, h: Tensor, goal: Tensor | None = None) -> Tensor:
        return torch.sigmoid(self.value_logits(h, goal))

    def value_of_transformed(self, h_i: Tensor, goal: Tensor | None = None) -> Tensor:
        """V(h'_i) of imagined goal states, h_i (..., h_dim) e.g. out["h_next"] -> (...) in (0,1)."""
        return self.value(h_i, goal)

    def prior_logits(self, h: Tensor, goal: Tensor | None = None, options: dict[str, Tensor] | None = None) -> Tensor:
        """p(a|h) logits: (B, num_labels) over the vocabulary, or, in a prompted model, (B, C) over C candidate
        options given as `options` = {"label": (B, C) key labels, "prompt": (B, C, prompt_dim), "option_goal":
        (B, C, option_goal_dim), "mask": (B, C) bool, False on padding (its logit is -1e9)}."""
        if not self.cfg.prompt_dim:
            return self.prior_head(h)
        if options is None:
            raise ValueError("this model's prior scores concrete options: pass options={label, prompt, ...}")
        c = options["label"].shape[1]
        parts = [self._with_goal(h, goal)[:, None, :].expand(-1, c, -1),
                 self.action_code(options["label"], options["prompt"])]
        if self.cfg.option_goal_dim:
            parts.append(options["option_goal"].to(h.dtype))
        logits = self.prior_head(torch.cat(parts, dim=-1)).squeeze(-1)
        mask = options.get("mask")
        return logits if mask is None else logits.masked_fill(~mask.bool(), -1e9)

    def confidence_logits(self, h: Tensor, action: Tensor, prompt: Tensor | None = None) -> Tensor | None:
        """Logits (B,N) of which hypothesis is right for this state and action (None without the head)."""
        if self.confidence_head is None:
            return None
        return self.confidence_head(torch.cat([h.expand(action.shape[0], -1), self.action_code(action, prompt)], dim=-1))

    def frame(self, action: Tensor, ee: Tensor, anchor: Tensor | None, yaw: Tensor | None = None) -> Tensor:
        """The fitted per-label part of the pose, (B, arm_dim): w_tool * ee + w_object * object + bias, and
        with a yaw frame w_yaw * the object's yaw (the yaw head's, folded by its symmetry) on the last dimension."""
        a = action.long()
        out = self.frame_tool[a] * ee + self.frame_bias[a]
        if anchor is not None:
            out = out + torch.cat([self.frame_object[a] * anchor, out.new_zeros(out.shape[0], out.shape[1] - ANCHOR_DIM)],
                                  dim=-1)
        if yaw is not None and hasattr(self, "frame_yaw"):
            # detached: atan2's gradient grows as 1 / |(cos, sin)|^2, and the pose error pushed through it made
            # the yaw head's training swing (its own terms train it)
            folded = self.folded_yaw(yaw.detach())
            out = out + torch.cat([out.new_zeros(out.shape[0], out.shape[1] - 1), (self.frame_yaw[a] * folded)[:, None]],
                                  dim=-1)
        return out

    def anchored(self, px: Tensor, height: Tensor) -> Tensor:
        """World positions (..., 3) of objects at pixels px (..., 2) with the height head's readings (..., 1), in
        height units: z is the height, x and y the anchor head's reading of the pixel's ray at that height (which
        reads it detached: the height's own terms train it); with camera_anchor the camera's ray through the pixel
        at that height."""
        if self.camera_ray is not None:
            return self.camera_ray(px, height * self.cfg.height_unit)
        xy = self.anchor(torch.cat([px, height.detach()], dim=-1))
        return torch.cat([xy, height * self.cfg.height_unit], dim=-1)

    def folded_yaw(self, yaw: Tensor) -> Tensor:
        """The object's yaw (B,) in the pose encoding's units (rad / pi), folded by its symmetry, from the yaw
        head's (cos, sin) of yaw_symmetry x yaw (B, 2)."""
        return torch.atan2(yaw[:, 1], yaw[:, 0]) / (self.cfg.yaw_symmetry * math.pi)

    # ---- the whole network ------------------------------------------------------------------------
    def forward(self, image: Tensor, ee: Tensor, gripper: Tensor, prev_label: Tensor, action: Tensor,
                noise: Tensor | None = None, prompt: Tensor | None = None, goal: Tensor | None = None,
                options: dict[str, Tensor] | None = None, blocks_px: Tensor | None = None) -> dict[str, Any]:
        """The whole network on a batch (see the class docstring); a prompted model also takes the actions'
        prompts and the prior's candidate options (`prior_logits`), a goal-conditioned one the goal codes.
        With blocks_px (B, M, 2), the pixels of every seen object of each image, and cfg.w_block_yaw, the yaw head
        also reads each of them ("blocks_yaw" (B, M, 2), for its training); with cfg.object_height so do the
        height head and the anchor ("blocks_height" (B, M), "blocks_anchor" (B, M, 3))."""
        h, skips = self.encode(image, ee, gripper, prev_label)
        out = self.imagine(h, skips, ee, action, noise, images=True, prompt=prompt, goal=goal)
        if blocks_px is not None and self.object_yaw is not None and self.cfg.w_block_yaw > 0:
            out["blocks_yaw"] = self.object_yaw.at_many(skips[2], blocks_px)
        if blocks_px is not None and self.object_height is not None:
            height = self.object_height.at_many(skips[2], blocks_px)                  # (B, M, 1) in height units
            out["blocks_height"] = height[..., 0] * self.cfg.height_unit
            out["blocks_anchor"] = self.anchored(blocks_px, height)
        v_logit = self.value_logits(h, goal)
        prior = self.prior_logits(h, goal, options) if (options is not None or not self.cfg.prompt_dim) else None
        out.update(value=torch.sigmoid(v_logit), value_logits=v_logit, prior_logits=prior, h=h)
        return out

    def imagine(self, h: Tensor, skips: list[Tensor], ee: Tensor, action: Tensor, noise: Tensor | None = None,
                images: bool = True, heatmap_logp: bool = True, prompt: Tensor | None = None,
                goal: Tensor | None = None, modes: int = 0, levels: Tensor | None = None,
                exclude: Tensor | None = None) -> dict[str, Any]:
        """The goals of `action` (B,) imagined from an encoded state (`encode`'s h and skips and the encoded
        tool pose ee, B rows, or one row shared by all B actions): forward's outputs but value,
        value_logits, prior_logits and h; without "image" when images=False (a planner that needs only
        the poses skips the decoder's convolutions), locate_logp None with heatmap_logp=False.

        `modes` > 0 (inference, a model with target keypoints): each row is imagined once per mode of its
        object's heatmap (`TargetLocator.modes`), rows b * modes + j, with "mode_mass" (B * modes,) the
        mode's probability; `scored_poses` folds them back into hypotheses of their row. With `levels` too
        (L >= 2 world heights an object can rest at) and a camera-anchored height head, each mode is imagined
        at the LEVEL_CHOICES levels nearest the height read there instead (`_at_levels`). `exclude` (B, 3): a
        world point per row that is not the row's object (the block in the hand, for a place's target): with
        modes and a camera-anchored model, the pixels whose rays pass within EXCLUDE_RADIUS_M of it are left out
        of the object's modes (a point far from the scene excludes nothing)."""
        b = action.shape[0]
        if noise is None:
            noise = self.sample_noise(b, h.device)
        height = None
        if modes and self.locator is not None:
            masked = None
            if exclude is not None and self.camera_ray is not None:
                hh, ww = skips[2].shape[-2:]
                masked = self.camera_ray.ray_distance(exclude.to(skips[2].dtype), hh, ww) < EXCLUDE_RADIUS_M
            target, mass = self.locator.modes(skips[2], action, modes, prompt, masked)
            target, mass, heat_logp = target.flatten(0, 1), mass.flatten(), None
            rows = [action, noise, prompt, ee, h, goal]
            action, noise, prompt, ee, h, goal = _each_row(rows, b, modes)
            b *= modes
            if levels is not None and self.object_height is not None and self.camera_ray is not None:
                height, weight = self._at_levels(self.object_height(skips[2], target[:, :2]), levels)
                action, noise, prompt, ee, h, goal, target = _each_row([action, noise, prompt, ee, h, goal, target],
                                                                       b, LEVEL_CHOICES)
                mass = mass.repeat_interleave(LEVEL_CHOICES, 0) * weight.flatten()
                height = height.reshape(-1, 1)
                b *= LEVEL_CHOICES
        else:
            target, heat_logp = self.locate(skips[2], action, heatmap_logp, prompt)
            mass = None
        locate_logp = None if heat_logp is None else heat_logp[:, 0]
        foot_logp = None if heat_logp is None or heat_logp.shape[1] < 2 else heat_logp[:, 1]
        if self.object_height is not None:  # the pixel's ray and the height read there (or a level chosen by it)
            if height is None:
                height = self.object_height(skips[2], target[:, :2])
            anchor = self.anchored(target[:, :2], height)
        else:
            anchor = self.anchor(target) if self.anchor is not None else None
        if self.object_yaw is not None:  # the object's yaw, read where it was located, joins what the rest reads
            yaw = self.object_yaw(skips[2], target[:, :2])
            target = torch.cat([target, yaw], dim=-1)
        else:
            yaw = None
        h, ee = h.expand(b, -1), ee.expand(b, -1)  # one observation's encoding serves every row
        if goal is not None:
            goal = goal.expand(b, -1)
        h_next = self.transform(h, action, noise, target=target, prompt=prompt)
        out: dict[str, Any] = self.decode(h_next, skips, target) if images else self.decoder.heads(h_next, target)
        if self.cfg.frame_fit:  # goal = the label's fitted frame (tool pose, object position) + residual
            frame = self.frame(action, ee, anchor, yaw)[:, None, :]
            if mass is not None:  # a mode's own expectation is the object's place: the residual's xy corrected
                # the whole map's expectation, which training read (measured: it moves a mode's goal off the block)
                out["arm"] = torch.cat([frame[..., :2].expand(-1, out["arm"].shape[1], -1),
                                        out["arm"][..., 2:] + frame[..., 2:]], dim=-1)
            else:
                out["arm"] = out["arm"] + frame
        vn_logit = self.value_logits(h_next, goal)
        out.update(h_next=h_next, value_next=torch.sigmoid(vn_logit), value_next_logits=vn_logit,
                   noise=noise, target=target, locate_logp=locate_logp, foot_logp=foot_logp, anchor=anchor, yaw=yaw,
                   confidence_logits=self.confidence_logits(h, action, prompt), mode_mass=mass)
        return out

    def _at_levels(self, reading: Tensor, levels: Tensor) -> tuple[Tensor, Tensor]:
        """The LEVEL_CHOICES of `levels` (L,) (m) nearest each height read (R, 1) (height units), in height units
        (R, LEVEL_CHOICES), and how likely each is given the reading (Gaussian, LEVEL_SIGMA_M; summing to 1)."""
        z = reading * self.cfg.height_unit
        d = (levels.to(z.dtype)[None, :] - z).abs()
        near = torch.topk(-d, LEVEL_CHOICES, dim=-1)
        chosen = levels.to(z.dtype)[near.indices]
        weight = torch.softmax(-(near.values ** 2) / (2 * LEVEL_SIGMA_M ** 2), dim=-1)
        return chosen / self.cfg.height_unit, weight

    @staticmethod
    def scored_poses(out: dict[str, Any], rows: int) -> tuple[Tensor, Tensor, Tensor | None]:
        """`imagine`'s key poses (rows, H, 6), their scores V(h') x p(hypothesis) x p(mode) (rows, H) and
        images (rows, H, 3, S, S) or None, with a moded call's modes folded into each row's H hypotheses."""
        score = out["value_next"]
        if out.get("confidence_logits") is not None:  # the imagined value, weighted by how likely this
            score = score * torch.softmax(out["confidence_logits"], dim=-1)  # hypothesis is the right one
        if out.get("mode_mass") is not None:  # and by how much of the object's heatmap its mode holds
            score = score * out["mode_mass"][:, None]
        image = out.get("image")
        return (out["arm"].reshape(rows, -1, out["arm"].shape[-1]), score.reshape(rows, -1),
                None if image is None else image.reshape(rows, -1, *image.shape[2:]))


def _each_row(tensors: list, b: int, n: int) -> list:
    """Each of `tensors` (rows of b, or one row shared by all, or None) with every row repeated n times in place."""
    return [t if t is None or (t.shape[0] == 1 and b > 1) else t.repeat_interleave(n, 0) for t in tensors]


def count_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


def save_checkpoint(model: GoalPredictor, path: str | Path | BinaryIO, **extra: Any) -> None:
    """torch.save({"config": cfg.to_dict(), "state_dict": ..., **extra}) to a path or a binary file;
    loadable with weights_only."""
    torch.save({"config": model.cfg.to_dict(), "state_dict": model.state_dict(), **extra},
               path if hasattr(path, "write") else Path(path))


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> tuple[GoalPredictor, dict]:
    """(model in eval mode, the whole checkpoint dict)."""
    ckpt = torch.load(Path(path), map_location=map_location, weights_only=True)
    model = GoalPredictor(ModelConfig.from_dict(ckpt["config"]))
    model.load_state_dict(ckpt["state_dict"])
    return model.eval(), ckpt
