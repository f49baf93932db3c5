"""Task-and-motion planning with a pluggable (learned) goal sampler, over domains (tamp.domains):
a UR5 stacking blocks (the default; `World` is its world) and a mobile base navigating a yard.

Public entry points: `load_problem`, `World`, `solve`, `WorldState`, `Observation`. Nothing here
imports torch (the learned sampler lives in the `learned` package).
"""
from .problem import ProblemError, load_problem
from .state import Observation, WorldState
from .world import World


def __getattr__(name: str):
    # `solve` is imported lazily so that `python -m tamp.solve` does not import tamp.solve twice
    if name == "solve":
        from .solve import solve

        return solve
    raise AttributeError(f"module 'tamp' has no attribute {name!r}")

__all__ = ["load_problem", "ProblemError", "World", "solve", "WorldState", "Observation"]
