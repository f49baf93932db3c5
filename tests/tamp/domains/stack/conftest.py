"""Stacking fixtures: the default scene's verified geometric plan, solved once for the execution and
physics tests."""
from pathlib import Path

import pytest

from tamp.problem import load_problem
from tamp.solver import solve

ROOT = Path(__file__).resolve().parents[4]


@pytest.fixture(scope="session")
def default_solve():
    """(problem, SolveResult) of problems/stack_obstacle.yaml, seed 0, geometric sampler: pick(yellow),
    place(yellow, on=green)."""
    problem = load_problem(ROOT / "problems/stack_obstacle.yaml", seed=0)
    r = solve(problem, "geometric", seed=0)
    assert r.success, r.reason
    return problem, r
