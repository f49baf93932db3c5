"""The GoalPredictor as the planner runs it: encode an observation once, imagine many actions' goals from it.

`TorchRuntime` wraps a `GoalPredictor` for inference: `torch.inference_mode`, the thread policy of
`learned.threads` (one thread: no oversubscription on a busy machine), the goal images decoded only when asked. It speaks numpy to
the sampler (`learned.sampler`), so the sampler does not depend on which runtime runs the network.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from .config import LOCATE_MODES
from .model import GoalPredictor
from .threads import planning_threads

@dataclass(frozen=True, eq=False)
class Encoding:
    """One observation through the encoder: what every action's proposals, the prior and the value reuse."""

    h: Any  # (1, h_dim) tensor
    skips: list  # the encoder's skip maps (1, ...) each
    ee: Any  # (1, 6) the encoded tool pose
    value: float  # V(h)
    prior: np.ndarray | None  # p(label | h) over the vocabulary, (L,); None for a prompted model (option_prior)
    goal: Any = None  # (1, goal_dim) the goal code the value read (goal-conditioned models)


class TorchRuntime:
    """A GoalPredictor in eval and inference mode on one device, with numpy in and out."""

    draws_images = True

    def __init__(self, model: GoalPredictor, device: str | torch.device | None = None,
                 threads: int | None = None) -> None:
        n = planning_threads(threads)
        if n is not None:
            torch.set_num_threads(n)  # process-wide: torch has no per-module setting
        self.device = torch.device(device or ("cuda" if torch.cuda.is_available() else "cpu"))
        self.model = model.to(self.device).eval()
        self.cfg = model.cfg

    @torch.inference_mode()
    def encode(self, image: np.ndarray, ee: np.ndarray, gripper: float, prev: int,
               goal: np.ndarray | None = None) -> Encoding:
        """Encode an observation (image (S,S,3) uint8, encoded tool pose (6,), gripper in [0,1], label index;
        the goal's code for a goal-conditioned model)."""
        img = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1).float().div(255.0)[None].to(self.device)
        ee_t = torch.from_numpy(np.asarray(ee, np.float32))[None].to(self.device)
        grip = torch.tensor([[gripper]], dtype=torch.float32, device=self.device)
        prev_t = torch.tensor([prev], device=self.device)
        h, skips = self.model.encode(img, ee_t, grip, prev_t)
        goal_t = None if goal is None else torch.from_numpy(np.asarray(goal, np.float32))[None].to(self.device)
        value = float(self.model.value(h, goal_t).reshape(-1)[0])
        prior = None if self.cfg.prompt_dim else torch.softmax(self.model.prior_logits(h), dim=-1)[0].cpu().numpy()
        return Encoding(h, skips, ee_t, value, prior, goal_t)

    @torch.inference_mode()
    def option_prior(self, enc: Encoding, labels: np.ndarray, prompts: np.ndarray, option_goal: np.ndarray) -> np.ndarray:
        """A prompted model's p(option | h) over C options (key-label indices (C,), prompts (C, P), goal
        relations (C, G)): a softmax of their scores, (C,)."""
        t = lambda a, dt=torch.float32: torch.from_numpy(np.asarray(a)).to(self.device, dt)[None]  # noqa: E731
        logits = self.model.prior_logits(enc.h, enc.goal, {"label": t(labels, torch.long), "prompt": t(prompts),
                                                           "option_goal": t(option_goal)})
        return torch.softmax(logits, dim=-1)[0].cpu().numpy()

    @torch.inference_mode()
    def imagine(self, enc: Encoding, actions: np.ndarray, noise: np.ndarray | None,
                images: bool = False, prompts: np.ndarray | None = None,
                levels: np.ndarray | None = None, exclude: np.ndarray | None = None) -> dict[str, np.ndarray | None]:
        """For rows of label indices (R,) with noise (R, N_H, noise_dim): the imagined key poses
        "arm" (R, H, 6), their scores "score" (R, H) = V(h') x p(hypothesis) x p(mode) (V(h') alone without a
        confidence head or modes) and, with images=True, the goal images "image" (R, H, 3, S, S) in [0, 1].
        H = N_H x LOCATE_MODES for a model that locates its objects (each mode of the heatmap), else N_H; with
        `levels` (L >= 2 heights, m, objects rest at) and a camera-anchored model, x LEVEL_CHOICES (GoalPredictor.imagine);
        `exclude` (R, 3): a world point per row that is not its object (GoalPredictor.imagine)."""
        action = torch.from_numpy(np.asarray(actions, np.int64)).to(self.device)
        z = None if noise is None else torch.from_numpy(np.asarray(noise, np.float32)).to(self.device)
        p = None if prompts is None else torch.from_numpy(np.asarray(prompts, np.float32)).to(self.device)
        lv = None if levels is None else torch.from_numpy(np.asarray(levels, np.float32)).to(self.device)
        ex = None if exclude is None else torch.from_numpy(np.asarray(exclude, np.float32)).to(self.device)
        out = self.model.imagine(enc.h, enc.skips, enc.ee, action, z, images=images, heatmap_logp=False,
                                 prompt=p, goal=enc.goal, modes=LOCATE_MODES, levels=lv, exclude=ex)
        arm, score, image = self.model.scored_poses(out, len(action))
        return {"arm": arm.cpu().numpy(), "score": score.cpu().numpy(),
                "image": image.cpu().numpy() if images else None}
