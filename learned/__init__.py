"""The learned goal sampler (Paxton et al.): network, training, evaluation. Imports torch.

    from learned import LearnedGoalSampler
    sampler = LearnedGoalSampler.load()            # shipped weights, CPU unless CUDA is present
"""
from .sampler import WEIGHTS, LearnedGoalSampler, weights_available

__all__ = ["LearnedGoalSampler", "weights_available", "WEIGHTS"]
