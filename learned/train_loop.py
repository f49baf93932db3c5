"""The steps of one learned.train run: the loss of a batch (its targets, the held-out loss) and the loop
that optimizes, logs, evaluates and checkpoints (train.train sets the run up and calls it)."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import torch

from tamp.registry import get_domain

from .augment import hue_augment
from .checkpoint import RunPosition
from .data import dataset_domain, model_inputs, model_targets
from .loss import mhp_loss
from .model import GoalPredictor
from .train_data import TrainBatches, to_device
from .train_log import PARTS, LossMeter, RunLog, progress_postfix

__all__ = ["targets", "heldout_loss", "TrainLoop"]


# ---- loss on a batch --------------------------------------------------------------------------------

def targets(model: GoalPredictor, b: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The loss targets; with cfg.w_latent > 0 also h_goal, the encoding of the real goal
    observation (whose previous label is the action), so that V(h'_i) of an imagined future is
    the value of a state the encoder knows (as in "Visual Robot Task Planning")."""
    t = model_targets(b)
    if model.cfg.w_latent > 0:
        with torch.no_grad():
            t["h_goal"] = model.encode(b["goal_image"], b["goal_arm"], b["goal_gripper"], b["action"])[0]
    return t


@torch.no_grad()
def heldout_loss(model: GoalPredictor, batches: list[dict], device: torch.device, seed: int = 0) -> dict[str, float]:
    """Mean loss parts over the batches in eval mode, with noise from a fixed generator (no global RNG)."""
    if not batches:
        return {}
    was_training = model.training
    model.eval()
    g = torch.Generator().manual_seed(int(seed) + 7919)
    sums = {p: 0.0 for p in PARTS}
    count = 0
    for b in batches:
        b = to_device(b, device)
        bs = b["image"].shape[0]
        noise = None
        if model.cfg.noise_dim:
            noise = torch.rand(bs, model.cfg.noise_dim, generator=g).to(device)
        out = model(b["image"], b["ee"], b["gripper"], b["prev_label"], b["action"], noise=noise, **model_inputs(b))
        total, parts = mhp_loss(out, targets(model, b), model.cfg)
        vals = {"total": total, **{p: parts.get(p, 0.0) for p in PARTS if p != "total"}}
        for p in PARTS:
            sums[p] += float(vals[p]) * bs
        count += bs
    model.train(was_training)
    return {p: sums[p] / count for p in PARTS}


# ---- the training loop ------------------------------------------------------------------------------

@dataclass
class TrainLoop:
    """The steps of one train() call, with their logging, evaluation and periodic checkpoints."""
    run: Any  # learned.train's _Run: the fixed context of the call
    model: GoalPredictor
    opt: torch.optim.Optimizer
    batches: TrainBatches | None
    test_batches: list[dict]
    log: RunLog
    bar: Any
    start: RunPosition
    step: int = 0
    train_time: float = 0.0      # seconds spent in training steps (no eval / checkpoint)
    trained_samples: int = 0
    last_train: dict[str, float] = field(default_factory=dict)
    last_test: dict[str, float] = field(default_factory=dict)
    t_call: float = field(default_factory=time.perf_counter)
    meter: LossMeter = field(init=False)

    def __post_init__(self) -> None:
        self.step = self.start.step
        self.meter = LossMeter(self.run.dev)

    def elapsed(self) -> float:
        """Seconds of the whole run (earlier calls included)."""
        return self.start.elapsed_s + time.perf_counter() - self.t_call

    def position(self) -> RunPosition:
        b = self.batches
        epoch, index = (b.epoch, b.index) if b is not None else (self.start.epoch, self.start.batch_in_epoch)
        return RunPosition(self.step, epoch, index, self.elapsed())

    def run_steps(self) -> None:
        tc, dev = self.run.tc, self.run.dev
        while self.step < tc.steps:
            t0 = time.perf_counter()
            b = to_device(next(self.batches), dev)
            self._optimize(b)
            self.step += 1
            if dev.type == "cuda" and (self.step % tc.log_every == 0 or self.step == tc.steps):
                torch.cuda.synchronize()
            dt = time.perf_counter() - t0
            bs = b["image"].shape[0]
            self.meter.add_time(bs, dt)
            self.train_time += dt
            self.trained_samples += bs
            self.bar.update(1)
            is_eval = self.step % tc.eval_every == 0 or self.step == tc.steps
            if self.step % tc.log_every == 0 or is_eval:
                self._log_interval(is_eval)
            if self.step % tc.checkpoint_every == 0 and self.step < tc.steps:
                self.run.save(self.model, self.opt, self.position())

    def _optimize(self, b: Mapping[str, torch.Tensor]) -> None:
        model, cfg = self.model, self.run.cfg
        if cfg.hue_augment > 0:  # seeded by the run's seed and the step: a resumed run turns the same batches
            hooks = get_domain(dataset_domain(self.run.ds)).learned.prompt
            g = torch.Generator().manual_seed(self.run.tc.seed * 1_000_003 + self.step)
            b = hue_augment(b, cfg.hue_augment, g, hooks.prompt_rgb, hooks.goal_rgb)
        out = model(b["image"], b["ee"], b["gripper"], b["prev_label"], b["action"], **model_inputs(b))
        loss, parts = mhp_loss(out, targets(model, b), cfg)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        if self.run.tc.grad_clip:
            torch.nn.utils.clip_grad_norm_(model.parameters(), self.run.tc.grad_clip)
        self.opt.step()
        self.meter.add_loss(loss, parts)

    def _log_interval(self, is_eval: bool) -> None:
        self.last_train = self.meter.means()
        if not all(math.isfinite(v) for v in self.last_train.values()):
            raise RuntimeError(f"loss became non-finite at step {self.step}: {self.last_train}")
        row: dict[str, Any] = {"step": self.step, "epoch": self.batches.epoch, "time_s": self.elapsed(),
                               "samples_per_s": self.meter.samples_per_s(),
                               **{f"train_{p}": v for p, v in self.last_train.items()}}
        if is_eval and self.test_batches:
            self.last_test = heldout_loss(self.model, self.test_batches, self.run.dev, self.run.tc.seed)
            row.update({f"test_{p}": v for p, v in self.last_test.items()})
        self.log.write(row)
        self.bar.set_postfix(progress_postfix(self.last_train, self.last_test), refresh=False)
        self.meter.reset()
