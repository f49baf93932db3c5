"""Why a solve went the way it did: per option, how many proposals were tried and which rule rejected each.

A `Diagnosis` is filled by `RecordingRefiner`, a wrapper around any domain's option refiner, so every
search (MCTS, greedy, PDDL skeletons) is counted the same way; the execution check's verdict is added
after the search. The solve JSON keeps the whole table (`diagnosis`); a failed solve prints the options
that never refined, each with its top reasons (`Diagnosis.report`).
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

EXAMPLE_CHARS = 240  # an example reason is cut to this length in the table (room for the colliding pairs)


@dataclass
class OptionTally:
    """The proposals of one option: tried, refined, and the failures counted by rule (kind)."""

    tried: int = 0
    refined: int = 0
    kinds: Counter = field(default_factory=Counter)
    stages: Counter = field(default_factory=Counter)  # the sub-action where a proposal failed
    examples: dict[str, str] = field(default_factory=dict)  # kind -> the first reason seen of it

    @property
    def failed(self) -> int:
        return self.tried - self.refined

    def top_kinds(self, n: int = 3) -> list[tuple[str, int]]:
        """The n most frequent failure kinds, most frequent first (ties by name)."""
        return sorted(self.kinds.items(), key=lambda kv: (-kv[1], kv[0]))[:n]

    def as_dict(self) -> dict:
        return {"tried": self.tried, "refined": self.refined,
                "failures": dict(sorted(self.kinds.items(), key=lambda kv: (-kv[1], kv[0]))),
                "stages": dict(sorted(self.stages.items(), key=lambda kv: (-kv[1], kv[0]))),
                "examples": dict(sorted(self.examples.items()))}


@dataclass
class Diagnosis:
    """Per-option proposal outcomes of one solve, plus the execution check's failure (if any)."""

    options: dict[str, OptionTally] = field(default_factory=dict)
    execution: dict | None = None  # {"kind": "kinematic"|"physics", "reason": ...} when the executed plan failed
    attempts: list | None = None  # a list to keep every (state, action, ok, kind) in (benchmarks group them)
    # a list to keep every attempt's (ok, end state, motion calls) in: a plan's options end in the very end states
    # of their attempts (`SearchOutcome.options`), so the motion splits over the plan, refined options off it and
    # rejected proposals (benchmarks/solve.py); the calls are counted where RecordingRefiner is given the stats
    motion: list | None = None
    advice: list[str] = field(default_factory=list)  # what to try instead (a failed learned solve's scene differences)
    # a failed search's orderings: {"deepest": its longest run of refined options, "never_reached": goal facts}
    search: dict | None = None
    # option -> (WorldState, ((body, body), ...)): its first goal in collision, for a recording that shows it
    collisions: dict = field(default_factory=dict, repr=False)

    def record(self, action: Any, ok: bool, kind: str = "", reason: str = "", stage: str = "",
               state: Any = None, end_state: Any = None, motion_calls: int = 0) -> None:
        """Count one refinement attempt of `action` (from `state`, kept only where `attempts` is a list; its end
        state and the motion calls it spent, only where `motion` is)."""
        if self.attempts is not None:
            self.attempts.append((state, action, ok, kind or ("" if ok else "other")))
        if self.motion is not None:
            self.motion.append((ok, end_state, motion_calls))
        tally = self.options.setdefault(str(action), OptionTally())
        tally.tried += 1
        if ok:
            tally.refined += 1
            return
        kind = kind or "other"
        tally.kinds[kind] += 1
        if stage:
            tally.stages[stage] += 1
        tally.examples.setdefault(kind, reason[:EXAMPLE_CHARS])

    @property
    def tried(self) -> int:
        return sum(t.tried for t in self.options.values())

    @property
    def failed(self) -> int:
        return sum(t.failed for t in self.options.values())

    def kinds(self) -> Counter:
        """Failures by rule over all options."""
        total: Counter = Counter()
        for t in self.options.values():
            total.update(t.kinds)
        return total

    def bottlenecks(self, n: int = 3) -> list[tuple[str, OptionTally]]:
        """The options that were tried and never refined, most-tried first; where every option refined
        at least once, the options with the most failures."""
        never = [(a, t) for a, t in self.options.items() if t.tried and not t.refined]
        pool = never or [(a, t) for a, t in self.options.items() if t.failed]
        return sorted(pool, key=lambda at: (-at[1].failed, at[0]))[:n]

    def report(self, n: int = 3, verbose: bool = False) -> list[str]:
        """Lines for a person: the bottleneck options with their top reasons (all options if verbose)."""
        if not self.options:
            return ["no proposal was refined (the search stopped before trying one)"]
        rules = ", ".join(f"{k} {c}" for k, c in sorted(self.kinds().items(), key=lambda kv: (-kv[1], kv[0])))
        lines = [f"proposals: {self.tried} tried, {self.failed} rejected" + (f"; by rule: {rules}" if rules else "")]
        if verbose:
            rows = sorted(self.options.items(), key=lambda at: (-at[1].tried, at[0]))
            head = "options (proposals tried / refined, top rules):"
        else:
            rows = self.bottlenecks(n)
            never = rows and not rows[0][1].refined
            head = ("options that never refined (proposals tried / refined, top rules):" if never
                    else "options with the most rejected proposals (proposals tried / refined, top rules):")
        if rows:
            lines.append(head)
        for action, t in rows:
            tops = ", ".join(f"{k} {c}" for k, c in t.top_kinds())
            lines.append(f"  {action}: {t.tried} / {t.refined}" + (f"; {tops}" if tops else ""))
            for k, _ in t.top_kinds(1):
                lines.append(f"    e.g. {t.examples[k]}")
        if self.search and self.search.get("deepest"):
            deepest = self.search["deepest"]
            lines.append(f"the deepest ordering the search refined ({len(deepest)} option{'s' if len(deepest) > 1 else ''}): "
                         + ", ".join(deepest))
        if self.search and self.search.get("never_reached"):
            lines.append("goal facts that held in no state the search reached: " + ", ".join(self.search["never_reached"]))
        if self.execution:
            lines.append(f"execution ({self.execution['kind']}): {self.execution['reason']}")
        return lines + self.advice

    def as_dict(self) -> dict:
        worst = self.bottlenecks(1)
        return {"proposals_tried": self.tried, "proposals_rejected": self.failed,
                "failures": dict(sorted(self.kinds().items(), key=lambda kv: (-kv[1], kv[0]))),
                "bottleneck": worst[0][0] if worst else None,
                "options": {a: t.as_dict() for a, t in sorted(self.options.items())},
                "execution": self.execution, "search": self.search, "advice": self.advice}


class RecordingRefiner:
    """A domain's option refiner that also counts every attempt in a Diagnosis (same answers, same order);
    given the solve's `stats` (tamp.plan.SearchStats), also the motion calls each attempt spent."""

    def __init__(self, refiner: Any, diagnosis: Diagnosis, stats: Any = None) -> None:
        self.inner, self.diagnosis, self.counted = refiner, diagnosis, stats

    def refine(self, state: Any, action: Any, proposal: Any):
        before = self.counted.motion_calls if self.counted is not None else 0
        ref = self.inner.refine(state, action, proposal)
        spent = self.counted.motion_calls - before if self.counted is not None else 0
        self.diagnosis.record(action, ref.ok, getattr(ref, "kind", ""), getattr(ref, "reason", ""),
                              getattr(ref, "stage", ""), state, getattr(ref, "end_state", None), spent)
        collision = getattr(ref, "collision", None)
        if collision is not None:
            self.diagnosis.collisions.setdefault(str(action), collision)
        return ref

    def __getattr__(self, name: str) -> Any:  # the inner refiner's other attributes (stats, world, ...)
        return getattr(self.inner, name)
