"""Demonstration records every domain's expert writes and the dataset store reads: trials and frames."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..state import Observation, WorldState


@dataclass
class Frame:
    """One sub-action: the observation at its start, its labels, and the observation at its end."""

    label: str
    prev_label: str
    start: int  # index into Trial.observations
    goal: int
    objects: tuple[str, ...] = ()  # the objects the frame's option is about: (object[, target])


@dataclass
class Trial:
    """One demonstration: observations (with their world states), frames, outcome."""

    seed: int
    success: bool = False
    failure: str = ""  # "" | contact | grasp | drop | time_out | planning | joint_limit | height
    reason: str = ""
    observations: list[tuple[Observation, WorldState]] = field(default_factory=list)
    frames: list[Frame] = field(default_factory=list)
    duration_s: float = 0.0
    object_rgba: dict[str, tuple[float, ...]] = field(default_factory=dict)  # each object's colour (RGBA in [0, 1])
    goal: str = ""  # the trial's goal, as the domain writes it (stacking: JSON of its on pairs and any_stack)
