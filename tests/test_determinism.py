"""Same seed, same result under any load: a seeded solve and a small datagen run once on an idle
machine and once beside busy-loop processes on every core (and with another worker count), and
their outputs must be identical, less the wall-clock timing fields."""
import multiprocessing
import os
import time
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np
import pytest

from tamp.datagen import generate, open_dataset
from tamp.problem import load_problem
from tamp.solver import result_json, solve

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems/stack_obstacle.yaml"


def _spin(seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pass


@contextmanager
def cpu_hogs(seconds: float = 300.0):
    """Busy-loop processes on every core while the block runs (stopped when it ends)."""
    ctx = multiprocessing.get_context("spawn")
    hogs = [ctx.Process(target=_spin, args=(seconds,), daemon=True) for _ in range(os.cpu_count() or 2)]
    for h in hogs:
        h.start()
    try:
        yield
    finally:
        for h in hogs:
            h.terminate()
            h.join()


def _untimed(plan_json: dict) -> dict:
    """The plan JSON without its wall-clock fields (plan and motion time)."""
    return {**plan_json, "stats": {k: v for k, v in plan_json["stats"].items() if not k.endswith("time_s")}}


@pytest.mark.parametrize("sampler,verify", [("geometric", "kinematic"), ("learned", "kinematic"), ("learned", "physics")])
def test_a_seeded_solve_is_identical_on_a_busy_machine(sampler, verify):
    """With physics (the CLI's default) the simulated verdict, final poses and simulated time are compared too."""
    seed = 5
    problem = load_problem(PROBLEM, seed=seed)
    idle = _untimed(result_json(solve(problem, sampler, seed=seed, verify=verify)))
    with cpu_hogs():
        busy = _untimed(result_json(solve(problem, sampler, seed=seed, verify=verify)))
    assert idle["success"] and idle["verification"]["kind"] == verify
    assert busy == idle


def _arrays(root: Path) -> dict:
    out = {}
    for shard in open_dataset(root).shards:
        with h5py.File(shard, "r") as f:
            f.visititems(lambda name, obj: out.__setitem__(f"{shard.name}/{name}", obj[()])
                         if isinstance(obj, h5py.Dataset) else None)
    return out


def test_a_small_dataset_is_identical_on_a_busy_machine_and_with_another_worker_count(tmp_path):
    generate(str(PROBLEM), tmp_path / "idle", 4, seed=9501, workers=1, shard_size=2, progress=False)
    with cpu_hogs():
        generate(str(PROBLEM), tmp_path / "busy", 4, seed=9501, workers=2, shard_size=2, progress=False)
    idle, busy = _arrays(tmp_path / "idle"), _arrays(tmp_path / "busy")
    assert idle.keys() == busy.keys() and len(idle) > 0
    for key in idle:
        assert np.array_equal(idle[key], busy[key]), key
