"""Whether evaluation worlds are really unseen, judged by content: a world's layout (where each named
object stands on the ground) against the layouts of a dataset's training worlds, rebuilt from its
problem file and trial seeds. Seeds alone say nothing: two seeds can draw the same spots."""
from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any, Iterable

import h5py
import numpy as np

from ..registry import domain_of
from ..problem import PROBLEMS, problem_from_dict
from ..yaml_read import read_yaml
from .store import Dataset

SAME_LAYOUT_M = 0.03  # every object within this of its namesake: the same spots up to their jitter


def layout(problem: Any) -> dict[str, np.ndarray]:
    """Object name -> (x, y) of a problem's scene (the domain's `layout` hook)."""
    hook = domain_of(problem).layout
    if hook is None:
        raise ValueError(f"the {domain_of(problem).name!r} domain defines no layout")
    return {name: np.asarray(xy, float)[:2] for name, xy in hook(problem).items()}


def training_layouts(ds: Dataset, *, heldout: Iterable[int] = ()) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """(object names, (N, n_objects, 2) positions, (N,) trial seeds) of the dataset's training worlds,
    rebuilt from its problem file and trial seeds; trial seeds in `heldout` are left out. The names are
    every object any of those worlds has (sorted); a world without one of them holds NaN there."""
    source = str(dataset_problem(ds))
    data = read_yaml(source)
    skip = set(int(s) for s in heldout)
    seeds = sorted({int(s) for shard in ds.shards for s in _trial_seeds(shard)} - skip)
    layouts = [layout(problem_from_dict(data, source, seed)) for seed in seeds]
    names = tuple(sorted({n for lay in layouts for n in lay}))
    rows = [[lay.get(n, (np.nan, np.nan)) for n in names] for lay in layouts]
    return names, np.array(rows, float).reshape(len(rows), len(names), 2), np.array(seeds, np.int64)


def dataset_problem(ds: Dataset) -> Path:
    """The dataset's problem file: its manifest's path when that file is there, else the shipped problem
    of the same name if its content is the same (sha256); FileNotFoundError otherwise."""
    path = Path(ds.manifest["problem"])
    if path.is_file():
        return path
    shipped = PROBLEMS / path.name
    if shipped.is_file() and hashlib.sha256(shipped.read_bytes()).hexdigest() == ds.manifest.get("problem_sha256"):
        return shipped
    raise FileNotFoundError(f"{ds.root}: its problem file {str(path)!r} is not here (nor a shipped file of that "
                            "name with the same content)")


def shares_layout(problem: Any, names: tuple[str, ...], train: np.ndarray, tol: float = SAME_LAYOUT_M) -> bool:
    """Whether some training world has exactly the objects of `problem` and puts every one within `tol`
    of where it stands."""
    lay = layout(problem)
    if not set(lay) <= set(names) or not len(train):
        return False
    xy = np.array([lay.get(n, (np.nan, np.nan)) for n in names], float)
    present = ~np.isnan(xy[:, 0])
    same_objects = (~np.isnan(train[:, :, 0]) == present).all(axis=1)
    far = np.linalg.norm(train[:, present] - xy[present], axis=-1).max(axis=1, initial=0.0)
    return bool((same_objects & (far <= tol)).any())


def _trial_seeds(shard: Path) -> np.ndarray:
    with h5py.File(shard, "r") as f:
        return f["trials/seed"][:]
