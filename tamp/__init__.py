"""Task-and-motion planning with a pluggable (learned) goal sampler, over domains (tamp.domains):
a UR5 stacking blocks (the default) and a mobile base navigating a yard.

Public entry points: `load_problem`, `make_world`, `WorldState`, `Observation`; the library call that plans is
`tamp.solver.solve` (`tamp.solve` is the command-line module, `python -m tamp.solve`). Nothing here imports torch
(the learned sampler lives in the `learned` package).
"""
from typing import Any

from .problem import ProblemError, load_problem
from .state import Observation, WorldState


def make_world(problem: Any, render: bool = True) -> Any:
    """The world of a problem's domain (Domain.make_world; for the stacking task its UR5 World):
    the Drake model that evaluates WorldStates (FK, IK, collisions, camera)."""
    from .registry import domain_of

    return domain_of(problem).make_world(problem, render=render)


__all__ = ["load_problem", "ProblemError", "make_world", "WorldState", "Observation"]
