"""The shipped weights by name (learned/weights/, package data), as tamp's shipped problems are named.

    default          the problem's domain's own shipped weights (stacking: `stack`, navigation: `navigate`)
    stack            learned/weights/model.pt: the four-colour stacking model
    NAME             learned/weights/NAME/model.pt (stack_prompted: any block colours; navigate)

A file that exists wins over a name; an unknown name's error lists the shipped ones.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from tamp.errors import UserError
from tamp.registry import DEFAULT_DOMAIN, get_domain
from tamp.resources import package_path

from .migrate import recorded_domain

WEIGHTS_DIR = package_path("learned", "weights")
WEIGHTS = WEIGHTS_DIR / "model.pt"  # the shipped weights named TOP_LEVEL (each domain's own: domain_weights)
DEFAULT = "default"  # the domain's own shipped weights (Domain.learned.weights)
TOP_LEVEL = "stack"  # the name of learned/weights/model.pt


def shipped_weights() -> dict[str, Path]:
    """Every shipped weights file by name (without `default`), sorted by name."""
    found = {TOP_LEVEL: WEIGHTS_DIR / "model.pt"} if (WEIGHTS_DIR / "model.pt").is_file() else {}
    found.update({d.name: d / "model.pt" for d in WEIGHTS_DIR.iterdir() if (d / "model.pt").is_file()})
    return dict(sorted(found.items()))


def shipped_names() -> tuple[str, ...]:
    """The names `--weights` takes: `default`, then the shipped weights' names."""
    return (DEFAULT, *shipped_weights())


def domain_weights(domain: str = DEFAULT_DOMAIN) -> Path:
    """The shipped weights file of a domain (its `default`)."""
    return package_path("learned") / get_domain(domain).learned.weights


def weights_available(path: str | Path | None = None, domain: str = DEFAULT_DOMAIN) -> bool:
    """Whether the given weights file (or the domain's shipped one) exists."""
    return Path(path or domain_weights(domain)).is_file()


def resolve_weights(path_or_name: str | os.PathLike | None, domain: str = DEFAULT_DOMAIN) -> Path:
    """The weights file a caller names: None or `default` for the domain's own; a file that exists, as given; a
    shipped name (or NAME.pt, no folder part); else a one-line UserError listing the shipped names."""
    if path_or_name is None:
        return domain_weights(domain)
    if os.path.isfile(path_or_name):
        return Path(path_or_name)
    text = os.fspath(path_or_name)
    name = text.removesuffix(".pt")
    if os.path.basename(text) == text:
        if name == DEFAULT:
            return domain_weights(domain)
        if name in shipped_weights():
            return shipped_weights()[name]
    if os.path.lexists(path_or_name):
        return Path(path_or_name)  # something is there: the reader says what is wrong with it
    raise UserError(f"{text}: weights file not found (shipped weights: {', '.join(shipped_names())}; "
                    "or train one: see learned/weights/MODEL_CARD.md)")


def weights_config(weights: str | os.PathLike) -> dict:
    """The config.json beside a weights file ({} when it is missing or unreadable)."""
    try:
        return json.loads((Path(weights).parent / "config.json").read_text())
    except (OSError, ValueError):
        return {}


def prompted_for(domain: str) -> tuple[str, ...]:
    """The names of the shipped prompted models of `domain` (they name objects by appearance: any colour)."""
    names = []
    for name, path in shipped_weights().items():
        cfg = weights_config(path)
        if (cfg.get("model") or {}).get("prompt_dim") and recorded_domain(cfg.get("dataset")) == domain:
            names.append(name)
    return tuple(names)
