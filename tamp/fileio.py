"""Writing files whole or not at all: a temporary file in the same folder, renamed into place."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write `text` to `path` atomically (readers see the old file or the new one, never half)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def unwritable_reason(path: str | os.PathLike) -> str | None:
    """Why `write_text_atomic(path, ...)` would fail, found without writing `path` (None when it
    would not): `path` is a folder, a parent is not a folder, or the folder that would hold it
    (or the nearest existing folder above, where the missing ones would be made) takes no new file.
    Probed with a temporary file that is removed at once, so it holds for read-only file systems
    and for root too."""
    path = Path(path)
    if path.is_dir():
        return "is a directory"
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        return f"{folder} is not a directory"
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as err:
        return f"cannot create a file in {folder} ({err.strerror or err})"
    os.close(fd)
    os.unlink(probe)
    return None
