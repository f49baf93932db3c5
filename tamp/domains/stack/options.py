"""The task model: high-level options, their labelled sub-actions, symbolic state, the option graph.

Options (after Paxton et al.'s stacking task):
  pick(b)          = align, grasp, close_gripper, lift
  place(b, on=t)   = align_with_stack, add_to_stack, open_gripper, align_with_stack_again, done

Label vocabulary (what datasets and the network use): "none" (root), then for every block b the
four pick sub-actions "pick(b):<sub>", then for every block t the five place sub-actions
"place(on=t):<sub>" (the held block is implied). 4 colours give 16 + 20 = 36 labels + "none";
the vocabulary grows with the blocks of a problem (9 labels a block). In a blocks world (surfaces in
play: `Problem.surface_names`) place(b, on=S) puts the block anywhere on surface S (or at its `at_pose`
goal there), labelled "place(on=S):<sub>" after the blocks' labels; unstacking is a pick of a block
that stands on a block. No block is placed on a box (a blocker).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ...state import ROOT_LABEL
from .types import GoalSpec

if TYPE_CHECKING:
    import networkx as nx

PICK_SUBACTIONS = ("align", "grasp", "close_gripper", "lift")
PLACE_SUBACTIONS = ("align_with_stack", "add_to_stack", "open_gripper", "align_with_stack_again", "done")
MAX_BLOCK_Z = 0.55  # m: a block carried above this is a failure (as in the papers' data)


def carry_limit(problem) -> float:
    """The height a carried block may not pass: MAX_BLOCK_Z above the highest surface of a blocks world
    (its tables may stand 0.325 m high), MAX_BLOCK_Z itself in a world without surfaces."""
    surfaces = getattr(problem, "surfaces", ())
    return MAX_BLOCK_Z + (max(s.top_z for s in surfaces) if surfaces else 0.0)


@dataclass(frozen=True, order=True)
class Action:
    """A high-level option: pick(block) or place(block, on=target)."""

    kind: str  # "pick" | "place"
    block: str
    target: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("pick", "place"):
            raise ValueError(f"unknown option kind {self.kind!r}")
        if (self.kind == "place") != (self.target is not None):
            raise ValueError("place needs a target; pick takes none")

    def __str__(self) -> str:
        return f"pick({self.block})" if self.kind == "pick" else f"place({self.block},on={self.target})"

    @property
    def subactions(self) -> tuple[str, ...]:
        return PICK_SUBACTIONS if self.kind == "pick" else PLACE_SUBACTIONS

    def labels(self) -> tuple[str, ...]:
        """The mid-level labels of this option's sub-actions, in order."""
        head = f"pick({self.block})" if self.kind == "pick" else f"place(on={self.target})"
        return tuple(f"{head}:{s}" for s in self.subactions)


@dataclass(frozen=True)
class SymbolicState:
    """What the task layer knows: which block stands on which, and what the gripper holds."""

    blocks: tuple[str, ...]
    on: frozenset[tuple[str, str]]  # (top, bottom) pairs; blocks not on a block stand on the table
    held: str | None = None
    # a blocks world's (empty otherwise): the surfaces, which block stands on which surface, the boxes
    # (no support), the `at_pose` objects at their pose, and the surface each `at_pose` goal is on
    surfaces: tuple[str, ...] = ()
    on_surface: frozenset[tuple[str, str]] = frozenset()
    boxes: frozenset[str] = frozenset()
    posed: frozenset[str] = frozenset()
    pose_support: frozenset[tuple[str, str]] = frozenset()

    def rests_on(self, block: str) -> str | None:
        """The block or surface `block` stands on (None: held, or on the table of a world without surfaces)."""
        return self.below(block) or next((t for b, t in self.on_surface if b == block), None)

    def below(self, block: str) -> str | None:
        return next((b for t, b in self.on if t == block), None)

    def above(self, block: str) -> str | None:
        return next((t for t, b in self.on if b == block), None)

    def clear(self, block: str) -> bool:
        return self.above(block) is None and block != self.held

    def towers(self) -> list[list[str]]:
        """Stacks bottom to top (a block alone on the table is a tower of one; the held block is in none)."""
        out = []
        for b in self.blocks:
            if b == self.held or self.below(b) is not None:
                continue
            tower = [b]
            while (nxt := self.above(tower[-1])) is not None:
                tower.append(nxt)
            out.append(tower)
        return out


def label_vocabulary(blocks: tuple[str, ...] | list[str],
                     surfaces: tuple[str, ...] | list[str] = ()) -> tuple[str, ...]:
    """All mid-level labels for these blocks (and surfaces), "none" first; a fixed, documented order."""
    labels = [ROOT_LABEL]
    for b in blocks:
        labels += Action("pick", b).labels()
    for t in (*blocks, *surfaces):
        labels += [f"place(on={t}):{s}" for s in PLACE_SUBACTIONS]
    return tuple(labels)


def all_actions(blocks: tuple[str, ...] | list[str]) -> tuple[Action, ...]:
    """Every high-level option over these blocks (picks, then places of b on t != b)."""
    picks = [Action("pick", b) for b in blocks]
    places = [Action("place", b, t) for b in blocks for t in blocks if t != b]
    return tuple(picks + places)


def legal_actions(s: SymbolicState) -> list[Action]:
    """Options whose preconditions hold: pick a clear block with an empty hand; place the held
    block on a clear other block."""
    if s.held is None:
        return [Action("pick", b) for b in s.blocks if s.clear(b)]
    return ([Action("place", s.held, t) for t in s.blocks if t != s.held and s.clear(t) and t not in s.boxes]
            + [Action("place", s.held, t) for t in s.surfaces])


def apply(s: SymbolicState, a: Action) -> SymbolicState:
    """The symbolic effect of an option (preconditions are checked)."""
    if a not in legal_actions(s):
        raise ValueError(f"{a} is not legal in this state")
    if a.kind == "pick":
        return replace(s, on=frozenset(p for p in s.on if p[0] != a.block), held=a.block,
                       on_surface=frozenset(p for p in s.on_surface if p[0] != a.block), posed=s.posed - {a.block})
    if a.target in s.surfaces:  # symbolically, an `at_pose` object placed on its goal's surface is placed at the pose
        posed = s.posed | ({a.block} if (a.block, a.target) in s.pose_support else set())
        return replace(s, on_surface=s.on_surface | {(a.block, a.target)}, held=None, posed=frozenset(posed))
    return replace(s, on=s.on | {(a.block, a.target)}, held=None)


def goal_reached(s: SymbolicState, goal: GoalSpec) -> bool:
    """The goal holds and the hand is empty."""
    if s.held is not None:
        return False
    if any(pair not in s.on and pair not in s.on_surface for pair in goal.on):
        return False
    if any(g.object not in s.posed for g in goal.at_pose):
        return False
    if goal.any_stack is not None and max((len(t) for t in s.towers()), default=0) < goal.any_stack:
        return False
    return True


def goal_progress(s: SymbolicState, goal: GoalSpec) -> float:
    """How much of the goal holds, in [0, 1]: the share of goal pairs standing on a correct
    foundation (their bottom block is itself where the goal wants it), and for `any_stack` the
    tallest tower's share of the height asked for. A search heuristic, not a learned value."""
    parts = []
    if goal.on:
        wanted = dict(goal.on)  # top -> bottom

        def grounded(top: str) -> bool:
            bottom = wanted[top]
            here = (top, bottom) in s.on or (top, bottom) in s.on_surface
            return here and (bottom not in wanted or grounded(bottom))

        parts.append(sum(grounded(t) for t in wanted) / len(wanted))
    if goal.at_pose:
        parts.append(sum(g.object in s.posed for g in goal.at_pose) / len(goal.at_pose))
    if goal.any_stack is not None:
        tallest = max((len(t) for t in s.towers()), default=1)
        parts.append(min(1.0, (tallest - 1) / max(1, goal.any_stack - 1)))
    return float(np.mean(parts)) if parts else 0.0


def goal_facts(s: SymbolicState, goal: GoalSpec) -> dict[str, bool]:
    """Each fact of the goal ("on(red, blue)", "at_pose(red)", "a tower of 3") and whether it holds in `s`."""
    facts = {f"on({top}, {bottom})": (top, bottom) in s.on or (top, bottom) in s.on_surface for top, bottom in goal.on}
    facts.update({f"at_pose({g.object})": g.object in s.posed for g in goal.at_pose})
    if goal.any_stack is not None:
        facts[f"a tower of {goal.any_stack}"] = max((len(t) for t in s.towers()), default=1) >= goal.any_stack
    return facts


def goal_text(goal: GoalSpec) -> str:
    """The goal as one JSON line (datasets store it per trial): {"on": [[top, bottom], ...], "any_stack": n}
    (and "at_pose": [[object, x, y, z, yaw], ...] when it has some)."""
    import json
    extra = {"at_pose": [[g.object, *g.position, g.yaw] for g in goal.at_pose]} if goal.at_pose else {}
    return json.dumps({"on": [list(p) for p in goal.on], "any_stack": goal.any_stack, **extra})


def option_graph(blocks: tuple[str, ...] | list[str], surfaces: tuple[str, ...] | list[str] = ()) -> "nx.DiGraph":
    """The labels as a graph: edges follow sub-actions within an option and the legal
    transitions between options (lift -> any place of that block; done -> any pick)."""
    import networkx as nx  # 0.4 s to import: only the callers of the graph (datagen, docs) pay it

    g = nx.DiGraph()
    g.add_nodes_from(label_vocabulary(blocks, surfaces))
    for a in all_actions(blocks) + tuple(Action("place", b, t) for b in blocks for t in surfaces):
        labels = a.labels()
        nx.add_path(g, labels)
    for b in blocks:
        g.add_edge(ROOT_LABEL, f"pick({b}):align")
        for t in (*blocks, *surfaces):
            if t != b:
                g.add_edge(f"pick({b}):lift", f"place(on={t}):align_with_stack")
        for t in (*blocks, *surfaces):
            g.add_edge(f"place(on={t}):done", f"pick({b}):align")
    return g


def can_follow(prev_label: str, action: Action) -> bool:
    """Whether `action` can start after the sub-action `prev_label`: after a pick's last sub-action the
    block is held, so only places of that block; after anything else (the start, a place) only picks."""
    head, _, sub = prev_label.partition(":")
    if head.startswith("pick(") and sub == PICK_SUBACTIONS[-1]:
        return action.kind == "place" and action.block == head[len("pick("):-1]
    return action.kind == "pick"
