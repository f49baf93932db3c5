"""The stacking task model in PDDL (unified-planning objects), for ``--search pddl``: blocks, towers
with their heights (for `any_stack` goals), pick from the table or from a block, place on a block.
Imported only by the PDDL search; it mirrors `options` (legal_actions, apply, goal_reached)."""
from __future__ import annotations

import unified_planning.shortcuts as up

from ...pddl.model import PddlModel
from .options import Action, SymbolicState
from .types import Problem


def pddl_model(problem: Problem) -> PddlModel:
    """The problem's blocks, options and goal as a PDDL domain and problem."""
    block, level = up.UserType("block"), up.UserType("level")
    on = up.Fluent("on", up.BoolType(), top=block, bottom=block)
    ontable, clear, holding = (up.Fluent(n, up.BoolType(), b=block) for n in ("ontable", "clear", "holding"))
    handempty = up.Fluent("handempty", up.BoolType())
    height = up.Fluent("height", up.BoolType(), b=block, l=level)  # b is the l-th block of its tower (l1: on the table)
    succ = up.Fluent("succ", up.BoolType(), l=level, next=level)  # static: next = l + 1

    p = up.Problem(problem.name)
    for f in (on, ontable, clear, holding, handempty, height, succ):
        p.add_fluent(f, default_initial_value=False)
    blocks = {n: up.Object(n, block) for n in problem.block_names}
    levels = [up.Object(f"l{i + 1}", level) for i in range(len(blocks))]
    p.add_objects([*blocks.values(), *levels])
    for lo, hi in zip(levels, levels[1:]):
        p.set_initial_value(succ(lo, hi), True)

    pick = up.InstantaneousAction("pick", b=block)  # from the table
    b = pick.parameter("b")
    for c in (handempty, clear(b), ontable(b), height(b, levels[0])):
        pick.add_precondition(c)
    for f, v in ((holding(b), True), (handempty, False), (clear(b), False), (ontable(b), False),
                 (height(b, levels[0]), False)):
        pick.add_effect(f, v)

    unstack = up.InstantaneousAction("unstack", b=block, below=block, l=level)  # from a block
    b, x, l = unstack.parameters
    for c in (handempty, clear(b), on(b, x), height(b, l)):
        unstack.add_precondition(c)
    for f, v in ((holding(b), True), (handempty, False), (clear(b), False), (on(b, x), False),
                 (clear(x), True), (height(b, l), False)):
        unstack.add_effect(f, v)

    place = up.InstantaneousAction("place", b=block, on=block, l=level, above=level)
    b, t, l, l2 = place.parameters
    for c in (holding(b), clear(t), height(t, l), succ(l, l2)):
        place.add_precondition(c)
    for f, v in ((on(b, t), True), (clear(b), True), (handempty, True), (height(b, l2), True),
                 (holding(b), False), (clear(t), False)):
        place.add_effect(f, v)
    p.add_actions([pick, unstack, place])

    p.add_goal(handempty)
    for top, bottom in problem.goal.on:
        p.add_goal(on(blocks[top], blocks[bottom]))
    n = problem.goal.any_stack
    if n is not None:
        if n > len(levels):
            p.add_goal(up.FALSE())
        elif n > 1:
            v = up.Variable("v", block)
            p.add_goal(up.Exists(height(v, levels[n - 1]), v))

    def facts(s: SymbolicState) -> frozenset:
        out = {handempty()} if s.held is None else {holding(blocks[s.held])}
        out |= {on(blocks[t], blocks[u]) for t, u in s.on}
        for tower in s.towers():
            out |= {ontable(blocks[tower[0]]), clear(blocks[tower[-1]])}
            out |= {height(blocks[name], levels[i]) for i, name in enumerate(tower)}
        return frozenset(out)

    def option_of(name: str, args: tuple[str, ...]) -> Action:
        return Action("pick", args[0]) if name in ("pick", "unstack") else Action("place", args[0], args[1])

    return PddlModel(p, (on, ontable, clear, holding, handempty, height), facts, option_of)
