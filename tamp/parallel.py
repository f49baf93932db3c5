"""Independent tasks run as Ray tasks, on a local Ray instance or a cluster, their results as they finish: what
datagen's `--ray` and the benchmarks' `--ray` share. Ray is an optional extra (``pip install 'tamp-imagine[ray]'``).

    for result in ray_results(plan_problem, [(path, seed), ...], address=None):   # None: a local instance
        ...

On a cluster (`ray start --head` on one machine, `ray start --address HEAD:6379` on the others, this package
installed on each), pass the head's address, e.g. ``--ray HEAD:6379``.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

from .errors import UserError


def ray_results(fn: Callable[..., Any], tasks: Sequence[tuple], address: str | None = None) -> Iterator[Any]:
    """fn(*task) for every task as a Ray task; each result as soon as it is done (not in the tasks' order)."""
    try:
        import ray
    except ImportError:
        raise UserError("Ray is not installed: pip install 'tamp-imagine[ray]' to run the tasks on Ray") from None
    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False, include_dashboard=False)
    remote = ray.remote(fn)
    pending = [remote.remote(*task) for task in tasks]
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        yield ray.get(ready[0])
