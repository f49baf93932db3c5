"""Named training recipes (learned/recipes/NAME.yaml): a model preset, the step count, the seed and the
model-config overrides of a shipped model's training command, so it is `--recipe NAME`, not a dozen flags;
and, for `python -m learned.build`, the datasets it trains on (`data`: problem, trials, seed, expert)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from tamp.errors import UserError
from tamp.resources import package_path

RECIPES = package_path(__package__) / "recipes"
KEYS = {"config", "steps", "seed", "batch_size", "lr", "set", "data"}
DATA_KEYS = {"problem", "trials", "seed", "out", "expert"}


def recipe_names() -> list[str]:
    """The shipped recipes' names."""
    return sorted(p.stem for p in Path(RECIPES).glob("*.yaml"))


def recipe_path(name: str) -> Path:
    """The recipe file of a shipped name or a path (one-line UserError when there is none)."""
    path = Path(name)
    if not path.is_file():
        path = Path(RECIPES) / f"{name}.yaml"
    if not path.is_file():
        raise UserError(f"--recipe: no recipe {name!r} (shipped: {', '.join(recipe_names()) or 'none'})")
    return path


def _read(name: str) -> tuple[Path, dict[str, Any]]:
    path = recipe_path(name)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as err:
        raise UserError(f"{path}: cannot read the recipe: {str(err).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: a recipe is a mapping of {', '.join(sorted(KEYS))}")
    unknown = sorted(set(data) - KEYS)
    if unknown:
        raise UserError(f"{path}: {unknown[0]}: unknown recipe key (expected one of {', '.join(sorted(KEYS))})")
    return path, data


def load_recipe(name: str) -> dict[str, Any]:
    """A recipe's training settings by shipped name or by path: {"config", "steps", ..., "set": [KEY=VALUE, ...]}
    (one-line UserError for an unknown name, a malformed file or an unknown key)."""
    path, data = _read(name)
    sets = data.get("set") or {}
    if not isinstance(sets, dict):
        raise UserError(f"{path}: set: expected a mapping of model-config fields to values")
    out = {k: v for k, v in data.items() if k not in ("set", "data")}
    out["set"] = [f"{k}={str(v).lower() if isinstance(v, bool) else v}" for k, v in sets.items()]
    return out


def load_recipe_data(name: str) -> list[dict[str, Any]]:
    """A recipe's datasets, in order: [{"problem", "trials", "seed", "out", "expert": [KEY=VALUE, ...]}, ...]
    (`out` defaults to the problem's stem; one-line UserError for a malformed entry)."""
    path, data = _read(name)
    items = data.get("data") or []
    if not isinstance(items, list):
        raise UserError(f"{path}: data: expected a list of datasets")
    out = []
    for i, item in enumerate(items):
        where = f"{path}: data[{i}]"
        if not isinstance(item, dict) or "problem" not in item or "trials" not in item:
            raise UserError(f"{where}: expected a mapping with problem and trials")
        unknown = sorted(set(item) - DATA_KEYS)
        if unknown:
            raise UserError(f"{where}.{unknown[0]}: unknown key (expected one of {', '.join(sorted(DATA_KEYS))})")
        if not isinstance(item["trials"], int) or item["trials"] < 1:
            raise UserError(f"{where}.trials: expected a whole number >= 1, got {item['trials']!r}")
        expert = item.get("expert") or {}
        if not isinstance(expert, dict):
            raise UserError(f"{where}.expert: expected a mapping of expert settings")
        out.append({"problem": str(item["problem"]), "trials": item["trials"], "seed": int(item.get("seed", 0)),
                    "out": str(item.get("out") or Path(str(item["problem"])).stem),
                    "expert": [f"{k}={v}" for k, v in expert.items()]})
    return out
