"""The value a domain hands the PDDL planner: its task model as a unified-planning problem, the
map from the symbolic state to that problem's facts, and from a plan's actions back to options."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable


@dataclass(frozen=True, eq=False)
class PddlModel:
    """A domain's task model in PDDL terms (built with unified-planning objects).

    problem: a `unified_planning.model.Problem` with the fluents, objects, action schemas and goal;
    its initial values of `state_fluents` are set by the planner from `facts` of the start state
    (static fluents keep the values the domain gave them).
    state_fluents: the fluents a symbolic state decides (every ground instance not in `facts` is false).
    facts(symbolic): the ground `state_fluents` expressions that hold in a symbolic state.
    option_of(action_name, object_names): the domain's option for one action of a plan (several
    schemas may map to one option, e.g. one schema per kind of support an object is taken from).
    obstructs(object_name, option): the ground fact that this object stands in the option's way (the
    option's preconditions then exclude it until the object is moved); None (the whole callable, or its
    value for an option) where the model has no such fact.
    """

    problem: Any
    state_fluents: tuple
    facts: Callable[[Any], frozenset]
    option_of: Callable[[str, tuple[str, ...]], Any]
    obstructs: Callable[[str, Any], Any] | None = None
