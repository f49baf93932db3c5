"""Busy-loop processes beside a benchmark, so that its under-load figure is one command (`--load N`).

    with busy_load(2):  # two processes spinning on the CPU until the block ends (or the benchmark dies)
        ...
"""
from __future__ import annotations

import atexit
import multiprocessing as mp
import signal
import sys
from contextlib import contextmanager
from typing import Iterator


def _spin() -> None:
    """Burn one core until terminated."""
    x = 0
    while True:
        x = (x * 1103515245 + 12345) & 0xFFFFFFFF


@contextmanager
def busy_load(n: int) -> Iterator[list]:
    """Run `n` busy-loop processes for the duration of the block; they are terminated when it ends, and
    at interpreter exit should the block never end (they are also daemons: they die with this process)."""
    procs = [mp.get_context("spawn").Process(target=_spin, daemon=True, name=f"busy-load-{i}") for i in range(n)]
    for p in procs:
        p.start()

    def stop() -> None:
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=5)

    atexit.register(stop)
    previous = signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # a killed benchmark still cleans up
    try:
        yield procs
    finally:
        stop()
        atexit.unregister(stop)
        signal.signal(signal.SIGTERM, previous)
