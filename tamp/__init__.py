"""Task-and-motion planning for a UR5 stacking blocks, with a pluggable (learned) goal sampler.

Public entry points: `load_problem`, `World`, `WorldState`, `Observation`. Nothing here imports torch.
"""
from .problem import ProblemError, load_problem
from .state import Observation, WorldState
from .world import World

__all__ = ["load_problem", "ProblemError", "World", "WorldState", "Observation"]
