"""Task-and-motion planning for a UR5 stacking blocks, with a pluggable (learned) goal sampler.

Public entry points: `load_problem`, `World`, `solve`, `WorldState`, `Observation`. Nothing here
imports torch (the learned sampler lives in the `learned` package).
"""
from .problem import ProblemError, load_problem
from .solve import solve
from .state import Observation, WorldState
from .world import World

__all__ = ["load_problem", "ProblemError", "World", "solve", "WorldState", "Observation"]
