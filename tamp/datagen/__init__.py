"""Demonstrations for the learned sampler: a noisy random expert, sharded HDF5 files, statistics."""
from .expert import Expert, ExpertConfig, Trial
from .run import generate, trial_seed
from .store import Dataset, DatasetError, open_dataset

__all__ = ["Expert", "ExpertConfig", "Trial", "generate", "trial_seed", "Dataset", "DatasetError", "open_dataset"]
