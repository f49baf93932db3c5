"""Load a problem file: read it strictly, pick its domain by the ``domain:`` key, and let that
domain's schema validate and sample it (same file and seed, same problem).

Every mistake in a file raises `ProblemError` (tamp.yaml_read), whose text is one line
``"<path>: <field>: <message>"``. A shipped problem (tamp/problems/NAME.yaml, package data) can be
named instead of given by path: ``load_problem("stack_obstacle")``; a file that exists wins over a name.
A file of another project's format (tamp.registry.IMPORTERS: drake-tamp's blocks worlds) is recognised
and converted first (``format="auto"``, the default), or named (``format="drake-tamp"``, or ``"ours"``).
"""
from __future__ import annotations

import dataclasses
import os
from typing import Any, Mapping

import numpy as np

from .resources import package_path
from .schema import SPLITS, Where, describe, expect_str, get_field
from .types import Extras
from .yaml_read import ProblemError, read_yaml

__all__ = ["ProblemError", "import_notes", "load_problem", "problem_file", "problem_from_dict", "shipped_problems"]

PROBLEMS = package_path(__package__, "problems")  # the shipped problem files, NAME.yaml


def shipped_problems() -> tuple[str, ...]:
    """The names of the shipped problems (tamp/problems/NAME.yaml), sorted."""
    return tuple(sorted(p.stem for p in PROBLEMS.glob("*.yaml")))


def problem_file(path_or_name: str | os.PathLike) -> str | os.PathLike:
    """The problem file a command line names: a file that exists, as given; else the shipped problem
    of that NAME (or NAME.yaml; no folder part); else the path as given when something is there (the
    reader says what is wrong with it). Nothing there: ProblemError "<path>: no such file (shipped
    problems: ...)"."""
    if os.path.isfile(path_or_name):
        return path_or_name
    text = os.fspath(path_or_name)
    name = text.removesuffix(".yaml")
    if name and os.path.basename(text) == text and name in shipped_problems():
        return PROBLEMS / f"{name}.yaml"
    if os.path.lexists(path_or_name):
        return path_or_name
    import difflib

    close = difflib.get_close_matches(os.path.basename(name), shipped_problems(), n=1, cutoff=0.75)
    hint = f"did you mean {close[0]}? " if close else ""
    raise ProblemError(text, "", f"no such file ({hint}shipped problems: {', '.join(shipped_problems())})")




def problem_from_dict(data: Any, source: str = "<dict>", seed: int = 0, split: str | None = None) -> Any:
    """Validate parsed problem data (as from a YAML file called `source`) and sample it with `seed`.

    The ``domain:`` key (default tamp.registry.DEFAULT_DOMAIN) chooses the schema: each domain parses its own file
    (tamp.domains), with the helpers and the one-line errors of tamp.schema. `split` asks for a
    training ("train", what None gives) or held-out ("test") world of a file that holds some of its
    content out of training (stack_random.yaml's held-out colours); other files ignore it.
    """
    from .registry import DEFAULT_DOMAIN, get_domain, known_domains  # the registry imports domains on demand

    root = Where(str(source))
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, (bool, np.bool_)) or seed < 0:
        Where(str(source), "seed").fail(f"expected a whole number >= 0, got {describe(seed)}")
    if split is not None and split not in SPLITS:
        Where(str(source), "split").fail(f"unknown split {describe(split)} (choose from {', '.join(SPLITS)})")
    if data is None:
        root.fail("the file is empty; expected a mapping at the top level")
    if not isinstance(data, dict):
        root.fail(f"expected a mapping at the top level, got {describe(data)}")
    name = get_field(data, "domain", root, expect_str, DEFAULT_DOMAIN)
    try:
        domain = get_domain(name)
    except KeyError:
        root.at("domain").fail(f"unknown domain {name!r} (known: {', '.join(known_domains())}, "
                               "or a module path whose module defines DOMAIN)")
    if split is None:  # a domain that knows no splits need not take the argument
        return domain.parse_problem(data, str(source), int(seed))
    return domain.parse_problem(data, str(source), int(seed), split=split)


def load_problem(path: str | os.PathLike, seed: int = 0, split: str | None = None, format: str = "auto",
                 robot: str | None = None) -> Any:
    """Read, validate and sample the problem file at `path`, or the shipped problem of that name
    (`problem_file`; same `seed` and `split`, same problem). `format` (tamp.registry.FORMATS): "auto"
    recognises another project's file and converts it, "ours" reads the file as ours, a format's name
    converts from it; what a conversion notes (objects our robot cannot reach) is `import_notes(problem)`.
    `robot` ("ur5", "panda") plans with that arm in place of the file's (which starts at its home when the file's
    start configuration is another arm's)."""
    from .registry import FORMATS, IMPORTERS, get_importer, known_domains

    if format not in FORMATS:
        raise ValueError(f"unknown problem format {format!r} (choose from {', '.join(FORMATS)})")
    path = problem_file(path)
    source = os.fspath(path)
    data, notes = read_yaml(path), []
    if format == "auto":  # a file naming one of our domains is ours: no importer is loaded to look at it
        ours = isinstance(data, dict) and data.get("domain") in known_domains()
        names = [] if ours else [name for name in IMPORTERS if get_importer(name).detect(data)]
    else:
        names = [format] if format in IMPORTERS else []
    if names:
        data, notes = get_importer(names[0]).load(data, source, robot)
    elif robot is not None:
        data = with_robot(data, robot)
    problem = problem_from_dict(data, source=source, seed=seed, split=split)
    if names and isinstance(getattr(problem, "extras", None), Mapping):  # what the conversion noted, built in
        problem = dataclasses.replace(problem, extras=Extras({**problem.extras, "format": names[0],
                                                              "import_notes": tuple(notes)}))
    return problem


def with_robot(data: Any, robot: str) -> Any:
    """A problem dict with its ``robot`` section's arm replaced by `robot`: the file's start configuration and
    opening are kept for the same arm and dropped for another (it starts at its home, fully open)."""
    if not isinstance(data, dict) or not isinstance(data.get("robot", {}), dict):
        return data
    from .robot import DEFAULT_ARM

    section = dict(data.get("robot", {}))
    if str(section.get("model", DEFAULT_ARM)).lower() != robot.lower():
        section = {k: v for k, v in section.items() if k not in ("start_q", "start_gripper")}
    section["model"] = robot
    return {**data, "robot": section}


def import_notes(problem: Any) -> tuple[str, ...]:
    """The notes of a problem converted from another format (one line each; none for our own files)."""
    extras = getattr(problem, "extras", None)
    return tuple(extras.get("import_notes", ())) if isinstance(extras, Mapping) else ()
