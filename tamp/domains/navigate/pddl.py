"""The navigation task model in PDDL (unified-planning objects), for ``--search pddl``: the robot
stands at one object's standoff (or elsewhere) and investigate(object) drives it to another's.
Imported only by the PDDL search; it mirrors `task` (legal_actions, goal_reached)."""
from __future__ import annotations

import unified_planning.shortcuts as up

from ...pddl.model import PddlModel
from .task import Investigate, NavSymbolic
from .types import NavProblem

ELSEWHERE = "elsewhere"  # the spot of a robot at no object's standoff (the start)


def pddl_model(problem: NavProblem) -> PddlModel:
    """The problem's objects, the investigate option and the goal as a PDDL domain and problem."""
    if ELSEWHERE in problem.object_names:
        raise ValueError(f"an object named {ELSEWHERE!r} clashes with the PDDL model's start spot")
    spot = up.UserType("spot")
    target = up.UserType("target", spot)
    robot_at = up.Fluent("robot_at", up.BoolType(), s=spot)
    p = up.Problem(problem.name)
    p.add_fluent(robot_at, default_initial_value=False)
    objects = {n: up.Object(n, target) for n in problem.object_names}
    elsewhere = up.Object(ELSEWHERE, spot)
    p.add_objects([*objects.values(), elsewhere])
    investigate = up.InstantaneousAction("investigate", o=target, src=spot)
    o, src = investigate.parameters
    investigate.add_precondition(robot_at(src))
    investigate.add_precondition(up.Not(robot_at(o)))
    investigate.add_effect(robot_at(src), False)
    investigate.add_effect(robot_at(o), True)
    p.add_action(investigate)
    p.add_goal(robot_at(objects[problem.goal.investigate]))

    def facts(s: NavSymbolic) -> frozenset:
        return frozenset({robot_at(elsewhere if s.at is None else objects[s.at])})

    return PddlModel(p, (robot_at,), facts, lambda name, args: Investigate(args[0]))
