"""Demonstrations for the learned sampler: trial records, a domain's expert run over many seeds,
sharded HDF5 files, statistics. The expert itself belongs to each domain (Domain.make_expert)."""
from .records import Frame, Trial
from .run import generate, trial_seed
from .store import Dataset, DatasetError, open_dataset

__all__ = ["Frame", "Trial", "generate", "trial_seed", "Dataset", "DatasetError", "open_dataset"]
