"""Where the shipped files live, found through importlib.resources (the same from a wheel, an editable
install or a checkout): the Drake models (URDF/SDF templates) every domain's world loads, and the
shipped problem files (`tamp.problem` looks names up there)."""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def package_path(package: str, *parts: str) -> Path:
    """The shipped file or folder `parts` of `package` on the file system.

    Drake and torch read files by name, so the package must be installed unpacked (a wheel or an
    editable install; not a zip), where importlib.resources hands out plain paths."""
    found = files(package).joinpath(*parts)
    if not isinstance(found, Path):
        raise RuntimeError(f"{package}: installed as {type(found).__name__}, not as files; install the wheel")
    return found


MODELS = package_path(__package__, "models")
"""The Drake models: tamp/models/ (primitive geometry only: no mesh or package:// references)."""
