"""Plan value objects: labelled steps with their trajectories, plans, search statistics, solve and execution results."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .diagnosis import Diagnosis
from .motion import Trajectory
from .protocol import Action
from .state import WorldState


@dataclass(frozen=True, eq=False)
class PlanStep:
    """One labelled sub-action: its goal TCP pose, the gripper opening after it, its motion.

    `waypoints` is the verified joint path; `trajectory` its time parameterization, made only
    for the steps of a chosen plan (search leaves it None while it explores).
    """

    action: Action
    label: str
    goal: np.ndarray
    gripper: float
    waypoints: np.ndarray
    trajectory: Trajectory | None = None
    start_state: WorldState | None = None  # the world state the step starts from (what is held, the gripper)


@dataclass(frozen=True, eq=False)
class Plan:
    """A sequence of options refined into sub-action steps."""

    options: tuple[Action, ...]
    steps: tuple[PlanStep, ...]

    @property
    def duration(self) -> float:
        return sum(s.trajectory.duration for s in self.steps)


@dataclass(frozen=True, eq=False)
class Refinement:
    """An option made concrete: its steps and the state after it, or why it cannot be done."""

    ok: bool
    reason: str = ""
    steps: tuple[PlanStep, ...] = ()
    end_state: WorldState | None = None
    kind: str = ""  # the rule that rejected it (e.g. "ik", "grasp_offset"), counted by tamp.diagnosis
    stage: str = ""  # the sub-action label where it failed
    # a goal in collision: (the state at its least-colliding configuration, the body pairs in contact there)
    collision: tuple | None = None


@dataclass(frozen=True)
class PlannedOption:
    """One option of a found plan: the option, its refined (untimed) steps and the state it ends in."""

    action: Action
    steps: tuple[PlanStep, ...]
    end_state: WorldState | None


@dataclass(frozen=True)
class SearchOutcome:
    """What every search returns (`run`): the plan (None when none was found), each of its options with the
    state it ends in, and why the search stopped: "found", "budget" (its counted iterations), "exhausted"
    (every option and proposal tried), "wall_clock" (the safety cap) or "engine_error" (a planner it calls
    failed: `engine_error` says how); `stop_detail` adds what the search tried (the PDDL search's skeletons)."""

    plan: Plan | None
    options: tuple[PlannedOption, ...] = ()
    stop_reason: str = "found"
    stop_detail: str = ""
    engine_error: str = ""
    deepest: tuple[str, ...] = ()  # a failed search's longest run of refined options, in order
    never_reached: tuple[str, ...] = ()  # the goal facts that held in no state the search reached

    @classmethod
    def of(cls, plan: "Plan | None", chosen, stop_reason: str, stop_detail: str = "",
           engine_error: str = "", deepest: tuple[str, ...] = (), never_reached: tuple[str, ...] = ()) -> "SearchOutcome":
        """The outcome of a search from its plan and its chosen (option, Refinement) pairs, in plan order."""
        if plan is None:
            return cls(None, (), stop_reason, stop_detail, engine_error, tuple(deepest), tuple(never_reached))
        options = tuple(PlannedOption(a, tuple(r.steps), r.end_state) for a, r in chosen or ())
        return cls(plan, options, "found", stop_detail, engine_error)


class Search(Protocol):
    """What every search is (`tamp.search.SEARCHES`: MCTS, greedy, PDDL skeletons): built with (world, sampler,
    refiner, SearchConfig, SearchStats, rng), it plans from a state with `run`, calling `progress` (when set)
    each iteration. MCTS and greedy also keep their tree (`root`, and `best`: the chosen (edge, child) pairs),
    which --imagine and a failed solve's recording read."""

    progress: Any  # None, or callable(iteration, budget, best_value, stats), e.g. tamp.progress

    def run(self, root_state: WorldState, prev_label: str = "none") -> SearchOutcome: ...


# SearchStats fields whose JSON key (`as_dict`, the plan JSON's `stats`) keeps the name users read
JSON_KEYS = {"iterations": "mcts_iterations"}


@dataclass
class SearchStats:
    """Counters of the JSON contract's `stats`. `iterations` counts the search's budgeted steps: MCTS descents,
    greedy's refined proposals, the PDDL search's refined proposals (`SearchConfig.max_iterations` caps each); its
    JSON key is "mcts_iterations", the name it had when MCTS was the only search."""

    plan_time_s: float = 0.0
    iterations: int = 0
    sampler_calls: int = 0
    ik_calls: int = 0
    motion_calls: int = 0
    motion_time_s: float = 0.0
    infeasible_proposals: int = 0
    proposals_checked: int = 0

    def as_dict(self) -> dict:
        return {JSON_KEYS.get(k, k): (round(v, 6) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True, eq=False)
class SolveResult:
    """What `solve` returns: the plan (if any), whether its execution was verified, and why not."""

    problem: str
    seed: int
    sampler: str
    solved: bool
    success: bool
    plan: Plan | None
    stats: SearchStats
    reason: str = ""
    frames: list = field(default_factory=list, repr=False)  # (t, WorldState) of the executed plan, for viz
    search: Search | None = field(default=None, repr=False)  # the search that ran (its tree, for --imagine)
    verification: dict | None = None  # {"kind", "verdict", "reason", "final_<noun>_poses", "sim_time_s"}
    diagnosis: Diagnosis | None = field(default=None, repr=False)  # each option's proposals, and why rejected
    search_name: str = "mcts"  # the search that ran ("mcts", "greedy", "pddl"; --search auto's choice)
    search_choice: str = ""  # why --search auto chose it ("" when the search was named)
    outcome: SearchOutcome | None = field(default=None, repr=False)  # what the search's run returned


@dataclass(eq=False)
class ExecutionResult:
    """Whether the executed plan reached the goal, why not, and the state timeline."""

    success: bool
    reason: str
    final_state: WorldState
    frames: list = field(default_factory=list, repr=False)  # (t, WorldState): thousands; not in the repr
    duration_s: float = 0.0
    steps_done: int = 0

    def __repr__(self) -> str:
        return (f"ExecutionResult(success={self.success}, reason={self.reason!r}, steps_done={self.steps_done}, "
                f"duration_s={self.duration_s:.2f}, frames=<{len(self.frames)} frames>)")


@dataclass(frozen=True)
class ExecutionNoise:
    """Execution error of one option's key motion (a stacking descent's end, a drive's end pose): a uniform
    draw in +-xy (m) and +-yaw (rad), plus fixed offsets injected at chosen executed options (a
    deterministic fault: `faults` holds (executed option index, dx, dy, dyaw))."""

    xy: float = 0.0
    yaw: float = 0.0
    faults: tuple[tuple[int, float, float, float], ...] = ()

    def scaled(self, k: float) -> "ExecutionNoise":
        """The same noise k times as large (faults unchanged)."""
        return ExecutionNoise(self.xy * k, self.yaw * k, self.faults)

    def draw(self, index: int, rng: np.random.Generator) -> np.ndarray:
        """The (dx, dy, dyaw) of the `index`-th executed option (always three draws, so a fault changes no other)."""
        u = rng.uniform(-1.0, 1.0, 3) * np.array([self.xy, self.xy, self.yaw])
        for i, dx, dy, dyaw in self.faults:
            if i == index:
                u = u + np.array([dx, dy, dyaw])
        return u


@dataclass(eq=False)
class OptionOutcome:
    """One option executed with noise: the state observed after it, why it stopped early ("" if it ran
    through), its frames (t from 0, WorldState) and its executed time."""

    state: WorldState
    reason: str = ""
    frames: list = field(default_factory=list, repr=False)
    duration_s: float = 0.0
