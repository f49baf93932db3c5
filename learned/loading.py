"""A weights file opened for planning: on ONNX Runtime from its export where one can run it, else on torch.

`open_weights` is what `LearnedGoalSampler.load` does before it builds the sampler: the file resolved
(`learned.shipped`), checked to be of the domain asked for (`learned.weights_domain`), and its network opened.
`read_model` and `torch_runtime` are the torch fallbacks of a sampler that runs the export: the GoalPredictor
itself, and a runtime that draws goal images (the export draws none).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tamp.errors import UserError
from tamp.registry import DEFAULT_DOMAIN, get_domain

from . import shipped
from .weights_domain import check_weights, first_line

if TYPE_CHECKING:
    from .model import GoalPredictor

RUNTIMES = ("auto", "onnx", "torch")


@dataclass(frozen=True)
class OpenedWeights:
    """A weights file's network: its label vocabulary, and either `runtime` (the ONNX export on ONNX Runtime,
    `model` None) or `model` (the GoalPredictor, `runtime` None: the sampler runs it on torch)."""

    path: Path
    vocabulary: tuple[str, ...]
    model: GoalPredictor | None = None
    runtime: Any = None


def open_weights(path: str | Path | None = None, device: str | None = None, domain: str = DEFAULT_DOMAIN, *,
                 images: bool = False, threads: int | None = None, runtime: str = "auto") -> OpenedWeights:
    """The weights `LearnedGoalSampler.load` is given (the domain's shipped ones by default), opened on the
    runtime it asks for ("auto": the export when it exists, was made from exactly this file, onnxruntime is
    installed and neither images nor a device were asked for, else torch). Weights of another domain, an
    unreadable file and an unusable export asked for by name are each a one-line UserError naming the file."""
    if get_domain(domain).learned is None:
        raise UserError(f"the {domain!r} domain has no learned sampler")
    if runtime not in RUNTIMES:
        raise UserError(f"runtime: unknown runtime {runtime!r} (choose from {', '.join(RUNTIMES)})")
    path = shipped.resolve_weights(path, domain)
    if not path.is_file():
        raise UserError(f"{path}: weights file not found (train one: see learned/weights/MODEL_CARD.md)")
    if runtime != "torch" and not images and device in (None, "cpu"):
        from . import onnx_runtime

        onnx = onnx_runtime.OnnxRuntime.open(onnx_runtime.graph_paths(path), onnx_runtime.sha256_of(path), threads)
        if onnx is not None:
            check_weights(path, onnx.vocabulary, onnx.domain, domain)
            return OpenedWeights(path, tuple(onnx.vocabulary), runtime=onnx)
    if runtime == "onnx":
        raise UserError(f"{path}: no usable ONNX export of these weights (onnxruntime installed, "
                        f"images off, and python -m learned.export {path})")
    from .model import load_checkpoint  # imports torch

    try:
        model, ckpt = load_checkpoint(path)
    except Exception as err:  # noqa: BLE001 - a truncated, corrupt or foreign file
        raise UserError(f"{path}: not a GoalPredictor checkpoint, or a corrupt one "
                        f"({type(err).__name__}: {first_line(err)})") from None
    vocab = ckpt.get("vocabulary")
    if not vocab:
        raise UserError(f"{path}: checkpoint has no label vocabulary")
    check_weights(path, tuple(vocab), ckpt.get("domain"), domain)
    return OpenedWeights(path, tuple(vocab), model=model)


def read_model(source: str | Path) -> GoalPredictor:
    """The GoalPredictor of a weights file (importing torch): what a sampler running the export reads when asked
    for its model."""
    from .model import load_checkpoint

    return load_checkpoint(source)[0]


def torch_runtime(model: GoalPredictor) -> Any:
    """A torch runtime of `model` that draws goal images, for a sampler whose runtime draws none (the export),
    with torch's thread setting left as it is."""
    from .runtime import TorchRuntime

    return TorchRuntime(model, None, 0)
