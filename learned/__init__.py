"""The learned goal sampler (Paxton et al.): network, training, evaluation.

    from learned import LearnedGoalSampler
    sampler = LearnedGoalSampler.load()            # shipped weights, on ONNX Runtime (their export)

Importing the package imports no torch; the training, evaluation and torch-run sampler modules do.
"""
from .sampler import LearnedGoalSampler
from .shipped import WEIGHTS, weights_available

__all__ = ["LearnedGoalSampler", "weights_available", "WEIGHTS"]
