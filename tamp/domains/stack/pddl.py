"""The stacking task model in PDDL (unified-planning objects), for ``--search pddl``: blocks, towers
with their heights (for `any_stack` goals), pick from the table or from a block, place on a block; in a
blocks world (surfaces in play) also pick from and place on a surface, place at an `at_pose` goal, no
place on a box, `obstructs(x, b)`: an object the search found in the way of every grasp of b (set by
`PddlModel.obstructs`; b is picked only when nothing obstructs it, and picking x clears what x obstructs), and
`outofreach(t)`: the bottom block of a tower the search found no place on reaches where it stands (nothing is
placed on t until t is moved).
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
    fluents = [on, ontable, clear, holding, handempty, height]
    extra = _surface_actions(p, problem, block, levels, fluents, holding, handempty, clear, height, place)

    p.add_goal(handempty)
    for top, bottom in problem.goal.on:
        if bottom in problem.surface_names:
            p.add_goal(extra["onsurface"](blocks[top], extra["surfaces"][bottom]))
        else:
            p.add_goal(on(blocks[top], blocks[bottom]))
    for g in problem.goal.at_pose:
        p.add_goal(extra["posed"](blocks[g.object]))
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
            if not extra:
                out.add(ontable(blocks[tower[0]]))
            out.add(clear(blocks[tower[-1]]))
            out |= {height(blocks[name], levels[i]) for i, name in enumerate(tower)}
        if extra:
            out |= {extra["onsurface"](blocks[b], extra["surfaces"][t]) for b, t in s.on_surface}
            out |= {extra["posed"](blocks[b]) for b in s.posed}
        return frozenset(out)

    def option_of(name: str, args: tuple[str, ...]) -> Action:
        if name in ("pick", "unstack", "pick_surface"):
            return Action("pick", args[0])
        return Action("place", args[0], args[1])

    def obstructs(x: str, a: Action):
        if a.kind == "pick":
            return extra["obstructs"](blocks[x], blocks[a.block])
        return extra["outofreach"](blocks[x]) if x in blocks and a.target in blocks else None

    return PddlModel(p, tuple(fluents), facts, option_of, obstructs if extra else None)


def _surface_actions(p, problem: Problem, block, levels, fluents: list, holding, handempty, clear, height,
                     place) -> dict:
    """A blocks world's surfaces: `onsurface`, `posed` (an `at_pose` object at its pose), the static
    `cube` (a support) and `posesurface` (the surface of an object's pose); pick from and place on a
    surface, place at the pose. Nothing for a problem without surfaces in play."""
    if not problem.surface_names:
        return {}
    surface = up.UserType("surface")
    onsurface = up.Fluent("onsurface", up.BoolType(), b=block, s=surface)
    posed = up.Fluent("posed", up.BoolType(), b=block)
    cube = up.Fluent("cube", up.BoolType(), b=block)  # static
    posesurface = up.Fluent("posesurface", up.BoolType(), b=block, s=surface)  # static
    for f in (onsurface, posed, cube, posesurface):
        p.add_fluent(f, default_initial_value=False)
    surfaces = {n: up.Object(n, surface) for n in problem.surface_names}
    p.add_objects(list(surfaces.values()))
    objs = {o.name: o for o in p.all_objects}
    for b in problem.blocks:
        if b.is_cube:
            p.set_initial_value(cube(objs[b.name]), True)
    for g in problem.goal.at_pose:
        if problem.pose_surface(g) in surfaces:
            p.set_initial_value(posesurface(objs[g.object], surfaces[problem.pose_surface(g)]), True)
    place.add_precondition(cube(place.parameter("on")))
    pick = up.InstantaneousAction("pick_surface", b=block, s=surface)
    b, sv = pick.parameters
    for c in (handempty, clear(b), onsurface(b, sv), height(b, levels[0])):
        pick.add_precondition(c)
    for f, v in ((holding(b), True), (handempty, False), (clear(b), False), (onsurface(b, sv), False),
                 (height(b, levels[0]), False), (posed(b), False)):
        pick.add_effect(f, v)
    acts = [pick]
    for name, at_pose in (("place_surface", False), ("place_pose", True)):
        a = up.InstantaneousAction(name, b=block, s=surface)
        b, sv = a.parameters
        a.add_precondition(holding(b))
        a.add_precondition(posesurface(b, sv) if at_pose else up.Not(posesurface(b, sv)))
        for f, v in ((onsurface(b, sv), True), (clear(b), True), (handempty, True), (height(b, levels[0]), True),
                     (holding(b), False)) + (((posed(b), True),) if at_pose else ()):
            a.add_effect(f, v)
        acts.append(a)
    p.add_actions(acts)
    fluents += [onsurface, posed]
    return {"onsurface": onsurface, "posed": posed, "surfaces": surfaces, "obstructs": _obstruction(p, block),
            "outofreach": _out_of_reach(p, block)}


def _obstruction(p, block):
    """The fluent `obstructs(x, b)` (not a state fluent: only learned facts set it, in the start state): every
    pick of b needs no x obstructing it, and every pick of x deletes each `obstructs(x, ·)`."""
    obstructs = up.Fluent("obstructs", up.BoolType(), x=block, b=block)
    p.add_fluent(obstructs, default_initial_value=False)
    v = up.Variable("v", block)
    for name in ("pick", "unstack", "pick_surface"):
        a = p.action(name)
        b = a.parameter("b")
        a.add_precondition(up.Forall(up.Not(obstructs(v, b)), v))
        a.add_effect(obstructs(b, v), False, forall=[v])
    return obstructs


def _out_of_reach(p, block):
    """The fluent `outofreach(t)` (learned only, in the start state, as `obstructs`): a tower on t tops out of
    the arm's reach where t stands, so no place on t is planned until t is moved (every pick of t deletes it)."""
    far = up.Fluent("outofreach", up.BoolType(), b=block)
    p.add_fluent(far, default_initial_value=False)
    place = p.action("place")
    place.add_precondition(up.Not(far(place.parameter("on"))))
    for name in ("pick", "unstack", "pick_surface"):
        a = p.action(name)
        a.add_effect(far(a.parameter("b")), False)
    return far
