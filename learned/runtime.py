"""The GoalPredictor as the planner runs it: encode an observation once, imagine many actions' goals from it.

`TorchRuntime` wraps a `GoalPredictor` for inference: `torch.inference_mode`, a thread policy that
does not oversubscribe a busy machine, the goal images decoded only when asked. It speaks numpy to
the sampler (`learned.sampler`), so the sampler does not depend on which runtime runs the network.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from tamp.cli import UserError

from .model import GoalPredictor

# Planning batches are small (one observation; a few actions x 4 hypotheses): a second intra-op
# thread saves little when idle and costs a lot when the cores are busy (they fight the planner's and
# the other processes' threads). TAMP_TORCH_THREADS overrides it; 0 keeps torch's own setting.
DEFAULT_THREADS = 1
THREADS_ENV = "TAMP_TORCH_THREADS"


def planning_threads(threads: int | None = None) -> int | None:
    """The intra-op thread count for planning: `threads` if given, else $TAMP_TORCH_THREADS, else
    DEFAULT_THREADS; None (or 0) means leave torch's setting alone."""
    if threads is None:
        text = os.environ.get(THREADS_ENV, "").strip()
        try:
            threads = int(text) if text else DEFAULT_THREADS
        except ValueError:
            raise UserError(f"${THREADS_ENV}: expected a whole number of threads, got {text!r}") from None
    return threads if threads and threads > 0 else None


@dataclass(frozen=True, eq=False)
class Encoding:
    """One observation through the encoder: what every action's proposals, the prior and the value reuse."""

    h: Any  # (1, h_dim) tensor
    skips: list  # the encoder's skip maps (1, ...) each
    ee: Any  # (1, 6) the encoded tool pose
    value: float  # V(h)
    prior: np.ndarray  # p(label | h) over the vocabulary, (L,)


class TorchRuntime:
    """A GoalPredictor in eval and inference mode on one device, with numpy in and out."""

    def __init__(self, model: GoalPredictor, device: str | torch.device | None = None,
                 threads: int | None = None) -> None:
        n = planning_threads(threads)
        if n is not None:
            torch.set_num_threads(n)  # process-wide: torch has no per-module setting
        self.device = torch.device(device or ("cuda" if torch.cuda.is_available() else "cpu"))
        self.model = model.to(self.device).eval()
        self.cfg = model.cfg

    @torch.inference_mode()
    def encode(self, image: np.ndarray, ee: np.ndarray, gripper: float, prev: int) -> Encoding:
        """Encode an observation (image (S,S,3) uint8, encoded tool pose (6,), gripper in [0,1], label index)."""
        img = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1).float().div(255.0)[None].to(self.device)
        ee_t = torch.from_numpy(np.asarray(ee, np.float32))[None].to(self.device)
        grip = torch.tensor([[gripper]], dtype=torch.float32, device=self.device)
        prev_t = torch.tensor([prev], device=self.device)
        h, skips = self.model.encode(img, ee_t, grip, prev_t)
        value = float(self.model.value(h).reshape(-1)[0])
        prior = torch.softmax(self.model.prior_logits(h), dim=-1)[0].cpu().numpy()
        return Encoding(h, skips, ee_t, value, prior)

    @torch.inference_mode()
    def imagine(self, enc: Encoding, actions: np.ndarray, noise: np.ndarray | None,
                images: bool = False) -> dict[str, np.ndarray | None]:
        """For rows of label indices (R,) with noise (R, N_H, noise_dim): the imagined key poses
        "arm" (R, N_H, 6), their scores "score" (R, N_H) = V(h') x p(hypothesis) (V(h') alone without a
        confidence head) and, with images=True, the goal images "image" (R, N_H, 3, S, S) in [0, 1]."""
        r = len(actions)
        expand = lambda t: t.expand(r, *t.shape[1:])  # noqa: E731 - one encoding, R rows, no copies
        action = torch.from_numpy(np.asarray(actions, np.int64)).to(self.device)
        z = None if noise is None else torch.from_numpy(np.asarray(noise, np.float32)).to(self.device)
        out = self.model.imagine(expand(enc.h), [expand(s) for s in enc.skips], expand(enc.ee), action, z,
                                 images=images)
        score = out["value_next"]
        if out.get("confidence_logits") is not None:  # the imagined value, weighted by how likely this
            score = score * torch.softmax(out["confidence_logits"], dim=-1)  # hypothesis is the right one
        return {"arm": out["arm"].cpu().numpy(), "score": score.cpu().numpy(),
                "image": out["image"].cpu().numpy() if images else None}
