"""Export a weights file's planning half to ONNX, for ONNX Runtime (`learned.onnx_runtime`).

    python -m learned.export [WEIGHTS.pt ...]   # default: every domain's shipped weights

Writes two graphs beside each weights file: `<stem>.encoder.onnx` (observation -> h, the
full-resolution features, V(h), p(label|h)) and `<stem>.imagine.onnx` (one encoding and R rows of
(action, noise) -> imagined key poses and their scores, no images). Each stores the source file's
sha256, label vocabulary, domain and model config, so a stale export is never used for newer
weights (the sampler falls back to torch). Needs the `onnx` package (`pip install 'tamp-imagine[export]'`);
running the exported graphs needs only `onnxruntime`, not torch.
"""
from __future__ import annotations

import argparse
import io
import json
import warnings
from pathlib import Path

import torch
from torch import nn

from tamp.cli import UserError, run_main
from tamp.fileio import write_bytes_atomic

from .config import LOCATE_MODES
from .model import GoalPredictor, load_checkpoint
from .onnx_runtime import graph_paths, sha256_of

OPSET = 17


class _Encoder(nn.Module):
    def __init__(self, model: GoalPredictor) -> None:
        super().__init__()
        self.model = model

    def forward(self, image, ee, gripper, prev, goal=None):
        h, skips = self.model.encode(image, ee, gripper, prev)
        value = self.model.value(h, goal).reshape(-1)
        if self.model.cfg.prompt_dim:  # a prompted model's prior scores options: the "prior" graph
            return h, skips[2], value, value.new_zeros(1, 1)
        return h, skips[2], value, torch.softmax(self.model.prior_logits(h), dim=-1)


class _Imagine(nn.Module):
    def __init__(self, model: GoalPredictor) -> None:
        super().__init__()
        self.model = model

    def forward(self, h, f_full, ee, action, noise=None, prompt=None, goal=None, levels=None, exclude=None):
        out = self.model.imagine(h, [None, None, f_full], ee, action, noise, images=False, heatmap_logp=False,
                                 prompt=prompt, goal=goal, modes=LOCATE_MODES, levels=levels, exclude=exclude)
        arm, score, _ = self.model.scored_poses(out, action.shape[0])
        return arm, score


class _Prior(nn.Module):
    """A prompted model's p(option | h): C options' key labels, prompts and goal relations -> softmax (C,)."""

    def __init__(self, model: GoalPredictor) -> None:
        super().__init__()
        self.model = model

    def forward(self, h, goal, label, prompt, option_goal):
        options = {"label": label[None], "prompt": prompt[None], "option_goal": option_goal[None]}
        return torch.softmax(self.model.prior_logits(h, goal, options), dim=-1)[0]


def export(weights: str | Path) -> dict[str, Path]:
    """Write the ONNX graphs of a GoalPredictor weights file (two; three for a prompted model); returns their paths."""
    weights = Path(weights)
    model, ckpt = load_checkpoint(weights)
    cfg = model.cfg
    meta = {"source_sha256": sha256_of(weights), "vocabulary": json.dumps(list(ckpt.get("vocabulary") or [])),
            "domain": json.dumps(ckpt.get("domain")), "config": json.dumps(cfg.to_dict()),
            "locate_modes": str(LOCATE_MODES), "excludes": "1"}
    s = cfg.image_size
    image, ee, grip, prev = torch.rand(1, 3, s, s), torch.rand(1, 6), torch.rand(1, 1), torch.zeros(1, dtype=torch.long)
    paths = graph_paths(weights)
    if not cfg.prompt_dim:
        paths["prior"].unlink(missing_ok=True)  # no prior graph for a fixed vocabulary (an older export's)
        del paths["prior"]
    goal = torch.rand(1, cfg.goal_dim) if cfg.goal_dim else None
    graphs = {name: io.BytesIO() for name in paths}  # built in memory, each written whole at the end
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the TorchScript-based exporter's deprecation and tracer notes
        enc_in, enc_names = (image, ee, grip, prev), ["image", "ee", "gripper", "prev"]
        if goal is not None:
            enc_in, enc_names = enc_in + (goal,), enc_names + ["goal"]
        torch.onnx.export(_Encoder(model), enc_in, graphs["encoder"], dynamo=False,
                          opset_version=OPSET, input_names=enc_names, output_names=["h", "f_full", "value", "prior"])
        h, skips = model.encode(image, ee, grip, prev)
        action = torch.zeros(2, dtype=torch.long)
        inputs, names, axes = (h, skips[2], ee, action), ["h", "f_full", "ee", "action"], {"action": {0: "rows"}}
        if cfg.noise_dim:
            inputs += (torch.rand(2, cfg.n_hypotheses, cfg.noise_dim),)
            names.append("noise")
            axes["noise"] = {0: "rows"}
        if cfg.prompt_dim:
            inputs += (torch.rand(2, cfg.prompt_dim),)
            names.append("prompt")
            axes["prompt"] = {0: "rows"}
        if goal is not None:
            inputs += (goal,)
            names.append("goal")
        if model.camera_ray is not None and model.object_height is not None:  # heights read at rest levels
            if len(inputs) != 7:
                raise UserError(f"{weights}: exporting a camera-anchored model needs its noise, prompt and goal inputs")
            inputs += (torch.tensor([0.025, 0.075, 0.125]), torch.tensor([[-0.4, 0.0, 0.1], [0.0, 0.0, -1000.0]]))
            names += ["levels", "exclude"]
            axes.update(levels={0: "levels"}, exclude={0: "rows"})
        torch.onnx.export(_Imagine(model), inputs, graphs["imagine"], dynamo=False, opset_version=OPSET,
                          input_names=names, output_names=["arm", "score"],
                          dynamic_axes={**axes, "arm": {0: "rows"}, "score": {0: "rows"}})
        if cfg.prompt_dim:
            c = 3
            prior_in = (h, goal if goal is not None else torch.zeros(1, 0), torch.zeros(c, dtype=torch.long),
                        torch.rand(c, cfg.prompt_dim), torch.rand(c, cfg.option_goal_dim))
            torch.onnx.export(_Prior(model), prior_in, graphs["prior"], dynamo=False, opset_version=OPSET,
                              input_names=["h", "goal", "label", "prompt", "option_goal"], output_names=["p"],
                              dynamic_axes={k: {0: "options"} for k in ("label", "prompt", "option_goal", "p")})
    import onnx

    for name, path in paths.items():
        proto = onnx.load_from_string(graphs[name].getvalue())
        for key, value in meta.items():
            proto.metadata_props.add(key=key, value=value)
        write_bytes_atomic(path, proto.SerializeToString())  # a failed write keeps the old export whole
    return paths


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m learned.export", description=__doc__.splitlines()[0])
    ap.add_argument("weights", nargs="*", type=Path, help="GoalPredictor weights files (default: the shipped ones)")
    args = ap.parse_args(argv)
    from tamp.registry import get_domain, known_domains

    from .shipped import domain_weights

    files = args.weights or [domain_weights(d) for d in known_domains() if get_domain(d).learned is not None]
    for f in files:
        if not f.is_file():
            raise UserError(f"{f}: weights file not found")
        for path in export(f).values():
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    run_main(main)
