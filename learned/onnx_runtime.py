"""The exported GoalPredictor (`learned.export`) on ONNX Runtime: the planner's poses without importing torch.

Same interface as `learned.runtime.TorchRuntime` for poses (`encode`, `imagine(images=False)`); goal
images need the torch runtime. Starting it costs ~0.1 s and ~45 MB where torch costs ~1.2 s and
~190 MB, which is most of a CLI solve's start-up and memory.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .config import LOCATE_MODES, NOWHERE, ModelConfig
from .threads import planning_threads

try:
    import onnxruntime as ort
except ImportError:  # an optional runtime: the torch one serves without it
    ort = None


GRAPHS = ("encoder", "imagine")  # every export's; a prompted model's also has "prior"
PROMPTED_GRAPHS = GRAPHS + ("prior",)


def graph_paths(weights: str | Path) -> dict[str, Path]:
    """The exported graphs' files of a weights file: {"encoder": <stem>.encoder.onnx, "imagine": ..., "prior": ...}
    beside it (the prior graph exists only for a prompted model)."""
    weights = Path(weights)
    return {g: weights.with_name(f"{weights.stem}.{g}.onnx") for g in PROMPTED_GRAPHS}


def sha256_of(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def available() -> bool:
    """Whether onnxruntime is installed."""
    return ort is not None


@dataclass(frozen=True, eq=False)
class OnnxEncoding:
    """One observation through the exported encoder."""

    h: np.ndarray
    f_full: np.ndarray
    ee: np.ndarray
    value: float
    prior: np.ndarray | None
    goal: np.ndarray | None = None


class OnnxRuntime:
    """The two exported graphs in ONNX Runtime sessions on the CPU, with the planning thread policy."""

    device = "cpu (onnxruntime)"
    draws_images = False  # poses only: goal images need the torch runtime

    def __init__(self, encoder: "ort.InferenceSession", imaginer: "ort.InferenceSession", cfg: ModelConfig,
                 vocabulary: tuple[str, ...], domain: str | None, prior: "ort.InferenceSession | None" = None) -> None:
        self.encoder, self.imaginer, self.prior, self.cfg = encoder, imaginer, prior, cfg
        self.imagine_inputs = {i.name for i in imaginer.get_inputs()}  # the exporter drops unused ones (ee
        # without a fitted frame)
        self.prior_inputs = set() if prior is None else {i.name for i in prior.get_inputs()}
        self.vocabulary, self.domain = vocabulary, domain  # as the export stores them

    @classmethod
    def open(cls, paths: dict[str, Path], source_sha256: str, threads: int | None = None) -> "OnnxRuntime | None":
        """The export of a weights file (`learned.export.graph_paths`) if onnxruntime is installed and both
        graphs exist, load and were made from exactly that file (its sha256); None otherwise (torch serves)."""
        if ort is None or not all(Path(paths[g]).is_file() for g in GRAPHS):
            return None
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = planning_threads(threads) or 0  # 0: onnxruntime's own choice
        opts.inter_op_num_threads = 1
        opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        opts.add_session_config_entry("session.intra_op.allow_spinning", "0")  # no busy-waiting on a busy machine
        try:
            encoder, imaginer = (ort.InferenceSession(str(paths[g]), opts, providers=["CPUExecutionProvider"])
                                 for g in GRAPHS)
            cfg = ModelConfig.from_dict(json.loads(encoder.get_modelmeta().custom_metadata_map["config"]))
            prior = None
            if cfg.prompt_dim:
                if not Path(paths["prior"]).is_file():
                    return None
                prior = ort.InferenceSession(str(paths["prior"]), opts, providers=["CPUExecutionProvider"])
            metas = [s.get_modelmeta().custom_metadata_map for s in (encoder, imaginer, prior) if s is not None]
            if any(m.get("source_sha256") != source_sha256 for m in metas):
                return None  # exported from other weights: stale
            if metas[1].get("locate_modes") != str(LOCATE_MODES):
                return None  # exported before inference read the heatmap's modes (or with another count): stale
            if cfg.camera_anchor and metas[1].get("excludes") != "1":
                return None  # a camera-anchored export from before a place's target left out the held block: stale
            m = metas[0]
            return cls(encoder, imaginer, cfg, tuple(json.loads(m["vocabulary"])), json.loads(m["domain"]), prior)
        except Exception:  # noqa: BLE001 - an unreadable export is no export: torch serves
            return None

    def encode(self, image: np.ndarray, ee: np.ndarray, gripper: float, prev: int,
               goal: np.ndarray | None = None) -> OnnxEncoding:
        img = (np.ascontiguousarray(image).transpose(2, 0, 1)[None].astype(np.float32)) / np.float32(255.0)
        ee_a = np.asarray(ee, np.float32)[None]
        feed = {"image": img, "ee": ee_a, "gripper": np.array([[gripper]], np.float32),
                "prev": np.array([prev], np.int64)}
        goal_a = None if goal is None else np.asarray(goal, np.float32)[None]
        if self.cfg.goal_dim:
            feed["goal"] = goal_a
        h, f_full, value, prior = self.encoder.run(None, feed)
        # the TorchScript-based exporter types the soft-argmax (and so h, V, p) as double: back to float32
        return OnnxEncoding(h.astype(np.float32), f_full, ee_a, float(value[0]),
                            None if self.cfg.prompt_dim else prior[0].astype(np.float32), goal_a)

    def option_prior(self, enc: OnnxEncoding, labels: np.ndarray, prompts: np.ndarray,
                     option_goal: np.ndarray) -> np.ndarray:
        """A prompted model's p(option | h) over C options (as `TorchRuntime.option_prior`)."""
        goal = enc.goal if enc.goal is not None else np.zeros((1, 0), np.float32)
        feed = {"h": enc.h, "goal": goal, "label": np.asarray(labels, np.int64),
                "prompt": np.asarray(prompts, np.float32), "option_goal": np.asarray(option_goal, np.float32)}
        return self.prior.run(None, {k: v for k, v in feed.items() if k in self.prior_inputs})[0].astype(np.float32)

    def imagine(self, enc: OnnxEncoding, actions: np.ndarray, noise: np.ndarray | None,
                images: bool = False, prompts: np.ndarray | None = None,
                levels: np.ndarray | None = None, exclude: np.ndarray | None = None) -> dict[str, Any]:
        if images:
            raise ValueError("the ONNX runtime imagines poses only; goal images need the torch runtime")
        feed = {"h": enc.h, "f_full": enc.f_full, "ee": enc.ee, "action": np.asarray(actions, np.int64)}
        if "levels" in self.imagine_inputs:
            if levels is None:
                raise ValueError("this export reads heights at rest levels: pass levels (the sampler's problem gives them)")
            feed["levels"] = np.asarray(levels, np.float32)
        if "exclude" in self.imagine_inputs:
            feed["exclude"] = np.asarray(np.tile(NOWHERE, (len(actions), 1)) if exclude is None else exclude, np.float32)
        if self.cfg.noise_dim:
            feed["noise"] = np.asarray(noise, np.float32)
        if self.cfg.prompt_dim:
            feed["prompt"] = np.asarray(prompts, np.float32)
        if self.cfg.goal_dim:
            feed["goal"] = enc.goal
        arm, score = self.imaginer.run(None, {k: v for k, v in feed.items() if k in self.imagine_inputs})
        return {"arm": arm, "score": score, "image": None}
