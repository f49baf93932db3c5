"""Task planning through PDDL: a domain's task model as a unified-planning problem, skeletons from
Fast Downward (pyperplan where it is missing), refined with any GoalSampler in the manner of
PDDLStream's focused algorithm (`focused.FocusedSearch`, ``python -m tamp.solve --search pddl``).

The planners are an optional extra (``pip install 'tamp-imagine[pddl]'``); importing this package imports
none of them: `model` holds the value object, `planner` and `focused` import unified-planning.
"""
from __future__ import annotations

import importlib

INSTALL_HINT = "pip install 'tamp-imagine[pddl]' (unified-planning, up-fast-downward, up-pyperplan)"
REQUIRED = ("unified_planning", "up_fast_downward", "up_pyperplan")


def missing_planners() -> list[str]:
    """The PDDL packages that cannot be imported (empty when the extra is installed)."""
    missing = []
    for name in REQUIRED:
        try:
            importlib.import_module(name)
        except ImportError:
            missing.append(name)
    return missing


def planners_installed() -> bool:
    """Whether --search pddl can run (unified-planning and a planner are installed), told without importing them."""
    import importlib.util

    found = {name for name in REQUIRED if importlib.util.find_spec(name) is not None}
    return "unified_planning" in found and bool({"up_fast_downward", "up_pyperplan"} & found)


def require_planners() -> None:
    """Raise a one-line ParameterError ("search: ...") saying what to install when unified-planning is missing;
    Fast Downward alone may be missing (pyperplan then plans)."""
    from ..errors import ParameterError

    missing = missing_planners()
    if "unified_planning" in missing or ("up_fast_downward" in missing and "up_pyperplan" in missing):
        raise ParameterError("search", f"pddl needs the PDDL planners ({', '.join(missing)} not installed): "
                             f"{INSTALL_HINT}")
