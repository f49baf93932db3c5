"""Headless Chromium screenshots of local HTML files, for tests that check what a page draws."""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

import numpy as np

CANDIDATES = ("/usr/bin/chromium", "chromium", "chromium-browser", "google-chrome")
# Offline, no first-run work; WebGL falls back to SwiftShader (software) under --disable-gpu.
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--mute-audio")


def find() -> str | None:
    """Path of a Chromium executable, or None when none is installed."""
    for name in CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def require(why: str) -> str:
    """The Chromium executable; without one the calling test is skipped on a developer's machine and
    fails in CI (CI=true), where .ci/run installs it: a page test must not silently not run there."""
    import pytest

    exe = find()
    if exe is None:
        message = f"chromium is not installed (apt-get install chromium): {why}"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message + " -- in CI a missing browser is a failure")
        pytest.skip(message)
    return exe


def screenshot(page: Path | str, png: Path, *, size: tuple[int, int] = (800, 600), budget_ms: int = 5000,
               timeout_s: float = 60.0, attempts: int = 3) -> np.ndarray:
    """Render `page` (a file, or an http URL) headless and screenshot it.

    A file is shot after `budget_ms` of virtual time. A live http page (Meshcat's, fed over a websocket)
    is shot on the real clock, when it has loaded or after `budget_ms`, whichever is first: on such a
    page the virtual clock stalls now and then (about 1 shot in 8 on a loaded 2-core machine, and a CI
    run once saw three stalls in a row), where the real clock drew it 12 times in 12 in about 3 s.
    Saves the screenshot to `png` and returns it as RGB floats in [0, 1], shape (H, W, 3). A run that
    hangs past `timeout_s` is retried up to `attempts` times in all.
    """
    import matplotlib.image

    exe = find()
    if exe is None:
        raise FileNotFoundError("chromium is not installed")
    live = str(page).startswith(("http://", "https://"))
    url = page if live else Path(page).resolve().as_uri()
    clock = f"--timeout={budget_ms}" if live else f"--virtual-time-budget={budget_ms}"
    png = Path(png)
    png.unlink(missing_ok=True)
    for attempt in range(attempts):
        with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
            cmd = [exe, *FLAGS, f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
                   clock, f"--screenshot={png}", url]
            # Own process group, so a hung browser is ended with all its helper processes.
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    start_new_session=True)
            try:
                _, err = proc.communicate(timeout=timeout_s)
                break
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
                if attempt == attempts - 1:
                    raise
    if not png.exists():
        raise RuntimeError(f"chromium wrote no screenshot (exit {proc.returncode}): {err[-2000:]}")
    return np.asarray(matplotlib.image.imread(png))[..., :3]
