"""ARCHITECTURE.md names only what exists: every name it cites in backticks is checked against the code.

- a path (``tamp/search.py``, ``stack/sim.py``, ``motion/``, ``tamp/domains/<name>/``) must exist, from the
  repository root or from ``tamp/`` or ``tamp/domains/`` (the document's shorthand); ``<name>`` and
  ``NAME`` stand for any one path part;
- a dotted name (``tamp.problem.load_problem``, ``solver.verify_plan``, ``domain.learned.weights``) must
  import and resolve, from the top or under ``tamp.`` / ``learned.``; ``domain.X`` is a `Domain` field,
  ``LearnedHooks.X`` one of its fields;
- a call ``f(a, b[, c])`` in the table of what a domain provides must be a `Domain` field, and every shipped
  domain's callable must take those parameters: the same number (the bracketed ones optional) under the
  same names (a one-letter parameter may be documented by what it stands for);
- ``key=value`` must be a parameter some shipped domain's callable takes;
- ``python -m MODULE ...`` must name an importable module (and its path arguments must exist);
- the module lists of the two shipped domains must be exactly their packages' modules;
- any other bare name must be an attribute of a core module, a `Domain` / hook field, a module or
  package under tamp/ or learned/, a shipped sampler or domain name, or a Drake class; the few words in
  backticks that are not code names (flags, labels, JSON keys, messages) are listed in NOT_NAMES.
"""
from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import inspect
import re
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "ARCHITECTURE.md"

# Backticked text that is not a code name: what a user types or reads, with why it is not checked.
NOT_NAMES = {
    '"none"': "the first label of every vocabulary (checked by test_vocabulary_starts_with_none)",
    "FILE: field.path: message": "the form of an error message",
    "pick(red):align": "a label", "pick:align": "a prompted label (a role)",
    "learned.train A B ...": "a command line (learned.train is checked)",
    "solve --execute": "a command line", "str()": "Python's str()", "domain:": "the problem file's key",
    "verification": "the plan JSON's key (checked by test_verification_is_a_json_key)",
    "split": "a parse_problem parameter (checked with its signature)",
}
BARE_MODULES = ("tamp", "tamp.registry", "tamp.plan", "tamp.state", "tamp.problem", "tamp.protocol", "tamp.solve",
                "tamp.scene", "tamp.schema", "learned", "learned.sampler")
DRAKE = ("pydrake.multibody.plant", "pydrake.geometry", "pydrake.systems.analysis", "pydrake.planning")


def cited() -> list[str]:
    """Every backticked span of the document, in order, once each."""
    spans = re.findall(r"`([^`\n]+)`", DOC.read_text())
    return list(dict.fromkeys(s.strip() for s in spans))


@lru_cache(maxsize=None)
def _domains():
    from tamp.registry import REGISTRY, get_domain

    return {name: get_domain(name) for name in REGISTRY}


def _fields(cls) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


def _resolve(dotted: str) -> bool:
    """Whether `dotted` is an importable module or an attribute path below one."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        module = ".".join(parts[:i])
        try:
            obj = importlib.import_module(module)
        except ImportError:
            continue
        for name in parts[i:]:
            if dataclasses.is_dataclass(obj) and isinstance(obj, type) and name in _fields(obj):
                obj = None  # a dataclass field (no class attribute without a default)
                continue
            if obj is None or not hasattr(obj, name):
                return False
            obj = getattr(obj, name)
        return True
    return False


def check_dotted(name: str) -> bool:
    from tamp.registry import Domain, LearnedHooks, PromptHooks

    head, _, rest = name.partition(".")
    if head == "domain":  # a field of the problem's Domain record
        first, _, more = rest.partition(".")
        if first not in _fields(Domain):
            return False
        return not more or (first == "learned" and more in _fields(LearnedHooks))
    if head in ("LearnedHooks", "PromptHooks"):
        return rest in _fields({"LearnedHooks": LearnedHooks, "PromptHooks": PromptHooks}[head])
    if head in ("", ) or name.startswith("."):
        return False
    return any(_resolve(prefix + name) for prefix in ("", "tamp.", "learned."))


def check_path(text: str) -> bool:
    pattern = re.sub(r"<[^>]+>|\bNAME\b", "*", text.rstrip("/"))
    for base in (ROOT, ROOT / "tamp", ROOT / "tamp" / "domains"):
        hits = list(base.glob(pattern)) if "*" in pattern else [base / pattern] if (base / pattern).exists() else []
        if hits and (not text.endswith("/") or any(h.is_dir() for h in hits)):
            return True
    return False


def _params(text: str) -> tuple[list[str], list[str]]:
    """(required, optional) parameter names of a documented call `f(a, b[, c])`; `x=...` is optional."""
    inner = text[text.index("(") + 1: text.rindex(")")]
    required_part, _, optional_part = inner.partition("[")
    names = lambda s: [p.strip().split("=")[0].strip() for p in s.replace("]", "").split(",") if p.strip()]  # noqa: E731
    required = [n for n in names(required_part)]
    optional = [n for n in required if False] + names(optional_part)
    for p in required_part.split(","):
        if "=" in p:
            optional.append(required.pop(required.index(p.split("=")[0].strip())))
    return required, optional


def _callables(name: str) -> list:
    """What a documented call's name refers to: every shipped domain's callable for a Domain field;
    else a function or method found by name (dotted, a core module's, the GoalSampler protocol's, the
    learned sampler's, a world's); [] if none."""
    from tamp.registry import Domain
    from tamp.protocol import GoalSampler
    from learned import LearnedGoalSampler

    if name in _fields(Domain):
        return [getattr(d, name) for d in _domains().values() if getattr(d, name) is not None]
    if "." in name:
        for prefix in ("", "tamp.", "learned."):
            if _resolve(prefix + name):
                module, _, attr = (prefix + name).rpartition(".")
                return [getattr(importlib.import_module(module), attr)]
        return []
    # the sampler protocol's methods first: tamp.protocol also has module-level prior/value/propose helpers
    owners = [GoalSampler, LearnedGoalSampler] + [type(_world(d)) for d in ("stack", "navigate")]
    owners += [importlib.import_module(m) for m in BARE_MODULES]
    return [getattr(o, name) for o in owners if callable(getattr(o, name, None))][:1]


def check_call(text: str) -> str:
    """'' if every callable a documented call `f(a, b[, c])` names takes those parameters, else why not."""
    name = text.split("(", 1)[0].strip()
    found = _callables(name)
    if not found:
        return f"no function or Domain field {name!r}"
    required, optional = _params(text)
    for fn in found:
        sig = inspect.signature(fn)
        params = [p for p in sig.parameters.values()
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name != "self"]
        if required == ["**kw"]:
            if not any(p.kind == p.VAR_KEYWORD for p in sig.parameters.values()):
                return f"{fn.__module__}.{fn.__qualname__} takes no **kwargs"
            continue
        at_least = sum(p.default is p.empty for p in params)
        if not (len(required) >= at_least and len(required) + len(optional) <= len(params)):
            return f"{fn.__module__}.{fn.__qualname__}{sig} does not take {text}"
        for doc, param in zip(required + optional, params):
            if doc != param.name and len(param.name) > 1:
                return f"{fn.__module__}.{fn.__qualname__}'s parameter {param.name!r} is documented as {doc!r}"
    return ""


def _bare_name_exists(name: str) -> bool:
    from tamp.registry import Domain, LearnedHooks, PromptHooks

    if name in _fields(Domain) | _fields(LearnedHooks) | _fields(PromptHooks):
        return True
    if any(hasattr(importlib.import_module(m), name) for m in BARE_MODULES):
        return True
    from learned import LearnedGoalSampler

    if hasattr(LearnedGoalSampler, name):
        return True
    if name in _domains() or any(name in d.samplers for d in _domains().values()):
        return True
    if name in ("tamp", "learned"):
        return True
    for pkg in ("tamp", "learned", "tamp.domains.stack", "tamp.domains.navigate"):
        if importlib.util.find_spec(f"{pkg}.{name}") is not None:
            return True
    if name == "DOMAIN":
        return all(hasattr(importlib.import_module(m), "DOMAIN") for m in ("tamp.domains.stack", "tamp.domains.navigate"))
    return any(hasattr(importlib.import_module(m), name) for m in DRAKE)


def signature_returns_a_type(text: str) -> bool:
    """`(seed) -> GoalSampler`: a signature shape whose return type exists."""
    returns = text.partition("->")[2].strip()
    return bool(returns) and (_bare_name_exists(returns) or check_dotted(returns))


def _method(text: str) -> bool:
    """`.name(args) -> Type` or `.attr`: what a returned object offers; the Type, if any, must exist."""
    returns = text.split("->", 1)[1].strip() if "->" in text else ""
    return not returns or _bare_name_exists(returns) or check_dotted(returns) or _resolve("tamp.plan." + returns) \
        or _resolve("tamp.datagen.records." + returns)


def problems() -> list[str]:
    """What is wrong with each backticked span, or [] when the document matches the code."""
    wrong = []
    for text in cited():
        if text in NOT_NAMES or text.startswith("-"):
            continue  # not a code name / a command-line flag
        if text.startswith("python -m "):
            words = text.split()
            if importlib.util.find_spec(words[2]) is None:
                wrong.append(f"`{text}`: no module {words[2]}")
            wrong += [f"`{text}`: no {w}" for w in words[3:] if "/" in w and not (ROOT / w).exists()]
        elif text.startswith("."):
            if not _method(text):
                wrong.append(f"`{text}`: its return type does not exist")
        elif "(" in text and not text.startswith("("):
            why = check_call(text)
            if why:
                wrong.append(f"`{text}`: {why}")
        elif re.fullmatch(r"\w+=\S+", text):  # a keyword argument: some Domain callable takes it
            key = text.split("=")[0]
            if not any(key in inspect.signature(fn).parameters for d in _domains().values()
                       for fn in vars(d).values() if callable(fn) and not isinstance(fn, type)):
                wrong.append(f"`{text}`: no Domain callable takes {key!r}")
        elif text.startswith("("):  # a signature shape such as `(seed) -> GoalSampler`: its return type exists
            if not signature_returns_a_type(text):
                wrong.append(f"`{text}`: a signature whose return type does not exist")
        elif text.endswith(": LearnedHooks") or text.startswith("prompt: "):
            field, cls = (s.strip() for s in text.split(":"))
            if not check_dotted(f"domain.{field}") and field not in _fields(importlib.import_module(
                    "tamp.registry").LearnedHooks):
                wrong.append(f"`{text}`: no field {field}")
            if not _bare_name_exists(cls):
                wrong.append(f"`{text}`: no {cls}")
        elif "/" in text or text.endswith((".py", ".yaml", ".md")):
            if not check_path(text):
                wrong.append(f"`{text}`: no such path")
        elif "." in text:
            if not check_dotted(text):
                wrong.append(f"`{text}`: does not resolve")
        elif not _bare_name_exists(text):
            wrong.append(f"`{text}`: no such name")
    return wrong


@lru_cache(maxsize=None)
def _world(name: str):
    """A world object's class is enough: build the shipped problem's world without rendering."""
    from tamp.problem import load_problem

    return _domains()[name].make_world(load_problem(name if name != "stack" else "stack_obstacle"), render=False)


def test_every_cited_name_exists():
    wrong = problems()
    assert not wrong, "ARCHITECTURE.md cites what the code does not have:\n" + "\n".join(wrong)


def test_domain_module_lists_are_the_packages():
    """The sentence listing stack/'s and navigate/'s modules names exactly the modules there."""
    text = " ".join(DOC.read_text().split())
    for pkg in ("stack", "navigate"):
        m = re.search(rf"`{pkg}/` \([^:]*:((?: `\w+`,?(?: and)?)+)\)", text)
        assert m, f"ARCHITECTURE.md lists {pkg}/'s modules"
        listed = set(re.findall(r"`(\w+)`", m.group(1)))
        there = {p.stem for p in (ROOT / "tamp/domains" / pkg).glob("*.py") if p.stem != "__init__"}
        assert listed == there, f"{pkg}/: listed but missing {sorted(listed - there)}, there but unlisted {sorted(there - listed)}"


def test_every_domain_field_is_in_the_table():
    """The table of what a domain provides has a row for every Domain field."""
    from tamp.registry import Domain

    table = DOC.read_text().split("## What a domain provides", 1)[1]
    rows = [line.split("|")[1] for line in table.splitlines() if line.startswith("| `")]
    documented = set(re.findall(r"`(\w+)", " ".join(rows)))
    missing = _fields(Domain) - documented
    assert not missing, f"Domain fields missing from ARCHITECTURE.md's table: {sorted(missing)}"


def test_verification_is_a_json_key():
    """The plan JSON a solve writes holds "verification" with what ran and what it found (read off the JSON)."""
    from tamp.problem import load_problem
    from tamp.solver import result_json, solve

    doc = result_json(solve(load_problem("explicit_scene"), "geometric", seed=0, max_iterations=20))
    assert doc["verification"]["kind"] == "kinematic" and doc["verification"]["verdict"] in ("verified", "failed")


def test_vocabulary_starts_with_none():
    from tamp.problem import load_problem

    for name in ("stack_obstacle", "navigate"):
        problem = load_problem(name)
        assert _domains()[problem.domain].vocabulary(problem)[0] == "none"


def test_the_checker_catches_drift():
    """The checks fail on the drift this test was written for, and on made-up names."""
    assert check_call("make_refiner(world, stats, seed, time_limit)")
    assert check_call("sampler_observation(world, state, symbolic, prev_label, image)")
    assert not check_call("sampler_observation(world, state, prev_label, image)")
    assert not check_call("parse_problem(data, source, seed[, split])")
    assert not check_dotted("tamp.solver.no_such_function") and check_dotted("solver.verify_plan")
    assert not check_dotted("domain.no_such_field") and check_dotted("domain.learned.weights")
    assert not check_path("tamp/no_such.py") and check_path("stack/sim.py") and check_path("tamp/domains/<name>/")
    assert not _bare_name_exists("NoSuchThing")
    assert signature_returns_a_type("(seed) -> GoalSampler") and not signature_returns_a_type("(seed) -> NoSuchSampler")
    assert not signature_returns_a_type("(seed)")
    assert check_call("propose(obs, action, k)") == "" and check_call("propose(obs, k)")
