"""What a failed solve attempted, for its recordings: the deepest path of options the search refined (from its
tree), as frames for --html and as rows for the --imagine grid, each with a caption that says it failed."""
from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from .registry import domain_of
from .plan import Plan, SolveResult


def deepest_path(search: Any) -> list[tuple[Any, Any]]:
    """The longest chain of refined (edge, child) pairs from the search tree's root (ties: the higher value
    at its end, then the first found); [] when nothing refined or the search keeps no tree (--search pddl)."""
    root = getattr(search, "root", None)
    if root is None:
        return []
    best: list = []
    best_key = (0, float("-inf"))
    stack = [(root, [])]
    while stack:
        node, path = stack.pop()
        key = (len(path), node.value)
        if path and key > best_key:
            best, best_key = path, key
        for edge in reversed(node.edges or []):
            for child in reversed(edge.children):
                if child.node is not None:
                    stack.append((child.node, path + [(edge, child)]))
    return best


def _tried_after(path: list, search: Any) -> str:
    """The options tried where the path ends, with how many of their proposals refined."""
    node = path[-1][1].node if path else getattr(search, "root", None)
    tried = [e for e in (getattr(node, "edges", None) or []) if e.children]
    parts = [f"{e.action} ({sum(c.refinement.ok for c in e.children)} of {len(e.children)} proposals refined)"
             for e in tried[:4]]
    return "; tried next: " + ", ".join(parts) if parts else ""


def attempted_caption(result: SolveResult, path: list) -> str:
    """One line: the solve failed, why, and what the recording shows."""
    done = ", ".join(str(e.action) for e, _ in path)
    shows = (f"the deepest attempt: {done} refined" if path else "the start: no option refined from it")
    return f"FAILED: {result.reason}. This recording shows {shows}{_tried_after(path, result.search)}"


def recording(result: SolveResult, world: Any, state: Any = None) -> tuple[list, str]:
    """(frames, caption) for --html / --meshcat: the executed (or simulated) run, captioned when it failed; for a
    solve with no plan, the deepest attempt replayed by the domain's kinematic execution (the start alone if
    nothing refined), captioned as such."""
    if result.plan is not None:
        if result.success:
            v = result.verification or {}
            how = "in physics" if v.get("kind") == "physics" else "by the kinematic rules"
            caption = (f"{result.problem} (seed {result.seed}): SUCCESS, {len(result.plan.options)} options, "
                       f"{result.plan.duration:.1f} s of motion, verified {how}; sampler {result.sampler}")
        else:
            caption = f"FAILED: {result.reason}. This recording shows the run that failed"
        return list(result.frames), caption
    collided = colliding_attempt(result)
    if collided is not None:
        option, (at, pairs) = collided
        shown = ", ".join(f"{a} with {b}" for a, b in pairs[:4]) + (", ..." if len(pairs) > 4 else "")
        return [(0.0, at)], (f"FAILED: {result.reason}. This recording shows {option}'s goal in collision, the "
                             f"colliding bodies in red: {shown}")
    state = world.initial_state() if state is None else state
    path = deepest_path(result.search)
    frames = [(0.0, state)]
    if path:
        domain = domain_of(world)
        steps = tuple(domain.timed(s, world) for _, c in path for s in c.refinement.steps)
        frames = domain.execute(world, state, Plan(tuple(e.action for e, _ in path), steps)).frames or frames
    return frames, attempted_caption(result, path)


def colliding_attempt(result: SolveResult) -> tuple[str, tuple] | None:
    """(option, (WorldState, pairs)) of a failed solve whose bottleneck option was refused for a goal in collision
    (its top rule), as MoveIt shows a colliding goal; None otherwise (a found plan, another rule)."""
    d = result.diagnosis
    if result.plan is not None or d is None or not getattr(d, "collisions", None):
        return None
    worst = d.bottlenecks(1)
    if not worst or worst[0][0] not in d.collisions or worst[0][1].top_kinds(1)[0][0] != "goal_collision":
        return None
    return worst[0][0], d.collisions[worst[0][0]]


def colliding_bodies(result: SolveResult) -> frozenset[str]:
    """The body names a failure recording colours (the pairs of `colliding_attempt`; a held block by its name)."""
    found = colliding_attempt(result)
    if found is None:
        return frozenset()
    return frozenset(name.removeprefix("held ") for pair in found[1][1] for name in pair)


def imagine_rows(search: Any) -> tuple[list[dict], str]:
    """(rows, title) for the imagine grid: the chosen plan's steps, or a failed search's deepest attempt (its
    steps marked "attempted", not "chosen")."""
    from .search import imagined_rows

    if getattr(search, "best", None):
        return imagined_rows(search), ""
    path = deepest_path(search)
    rows = imagined_rows(SimpleNamespace(root=getattr(search, "root", None), best=path))
    for row in rows:
        for entry in row["entries"]:
            if entry["status"] == "chosen":
                entry["status"] = "attempted"
    return rows, (f"no plan: the deepest attempt ({len(path)} option{'s' if len(path) != 1 else ''} refined, "
                  "then nothing)")
