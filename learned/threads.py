"""How many threads the network may use while planning (torch and ONNX Runtime alike).

Planning batches are small (one observation; a few options x 4 hypotheses): a second intra-op
thread saves little on an idle machine and costs a lot on a busy one, where the threads fight the
planner and the other processes for the cores (benchmarks/propose.py measures both). So the sampler
runs the network on one thread unless told otherwise: `threads=` when it is built, or
$TAMP_TORCH_THREADS (0: leave the runtime's own default).
"""
from __future__ import annotations

import os

from tamp.errors import UserError

DEFAULT_THREADS = 1
THREADS_ENV = "TAMP_TORCH_THREADS"


def planning_threads(threads: int | None = None) -> int | None:
    """The intra-op thread count for planning: `threads` if given, else $TAMP_TORCH_THREADS, else
    DEFAULT_THREADS; None (from 0) means leave the runtime's setting alone."""
    if threads is None:
        text = os.environ.get(THREADS_ENV, "").strip()
        try:
            threads = int(text) if text else DEFAULT_THREADS
        except ValueError:
            raise UserError(f"${THREADS_ENV}: expected a whole number of threads, got {text!r}") from None
    return threads if threads and threads > 0 else None
