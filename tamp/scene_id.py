"""Which scene a plan belongs to: a content hash of the scene as resolved (the domain's explicit scene data,
canonical) and its object names, written into the plan JSON (`tamp.solve --json`) and checked by tamp.verify."""
from __future__ import annotations

import hashlib
import json
from typing import Any

from .errors import UserError
from .registry import domain_of

DIGITS = 6  # floats are compared to 1e-6: a scene file written and read back hashes as the scene it came from
OVERRIDE_FLAG = "--allow-other-scene"


def _canonical(value: Any) -> Any:
    """`value` with floats rounded to DIGITS (and -0.0 as 0.0), tuples as lists: the same scene, the same text."""
    if isinstance(value, float):
        return round(value, DIGITS) + 0.0
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    return value


def _names_in(value: Any) -> list[str]:
    """Every mapping key and every "name" entry in scene data, in order."""
    if isinstance(value, dict):
        own = [value["name"]] if isinstance(value.get("name"), str) else []
        return own + [n for k, v in value.items() for n in [str(k), *_names_in(v)]]
    if isinstance(value, list):
        return [n for v in value for n in _names_in(v)]
    return []


def _object_names(domain: Any, problem: Any, data: dict) -> list[str]:
    """The names of the scene's objects: the domain's (`Domain.object_names`) that the scene holds, then the other
    named entries of its top-level lists (obstacles)."""
    present = set(_names_in(data))
    names = [n for n in domain.object_names(problem) if n in present]
    names += [item["name"] for v in data.values() if isinstance(v, list)
              for item in v if isinstance(item, dict) and isinstance(item.get("name"), str)]
    return list(dict.fromkeys(names))


def scene_record(problem: Any) -> dict | None:
    """{"hash": "sha256:...", "objects": [...], "problem", "seed"} of a problem's scene; None for a domain
    that cannot write its scenes (`Domain.scene_data`). The problem's name is not part of the content."""
    domain = domain_of(problem)
    if domain.scene_data is None:
        return None
    data = domain.scene_data(problem)
    content = {k: v for k, v in data.items() if k != "name"}
    text = json.dumps(_canonical(content), sort_keys=True, separators=(",", ":"))
    return {"hash": "sha256:" + hashlib.sha256(text.encode()).hexdigest(), "objects": _object_names(domain, problem, data),
            "problem": str(getattr(problem, "name", "")), "seed": getattr(problem, "seed", None)}


def _describe(record: dict, where: str) -> str:
    """One scene in a message: where it comes from, its short hash and its objects."""
    return f"{where} ({record['hash'][:19]}, objects {', '.join(record['objects']) or 'none'})"


def check_plan_scene(doc: dict, problem: Any, plan_path: str, scene_path: str, allow_other: bool = False) -> str:
    """Whether the plan `doc` was made for `problem`'s scene: "" when it was; a one-line warning when the plan
    records no scene (an old file) or `allow_other` replays another scene's plan on purpose; else a UserError
    naming both scenes."""
    saved = doc.get("scene") if isinstance(doc, dict) else None
    here = scene_record(problem)
    if here is None:
        return ""
    if not isinstance(saved, dict) or not isinstance(saved.get("hash"), str):
        return (f"warning: {plan_path} records no scene (a plan file from before scene hashes): replaying it on "
                f"{scene_path} unchecked")
    if saved["hash"] == here["hash"]:
        return ""
    theirs = _describe({"objects": [], **saved}, f"{saved.get('problem') or 'a problem'} at seed {saved.get('seed')}")
    ours = _describe(here, str(scene_path))
    if allow_other:
        return f"warning: {OVERRIDE_FLAG}: replaying {plan_path}, a plan of {theirs}, on another scene: {ours}"
    raise UserError(f"{plan_path}: scene: a plan of {theirs}, not of {ours}; replay it on the scene it was made for, or on purpose with "
                    f"{OVERRIDE_FLAG}")
