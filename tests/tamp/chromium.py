"""Headless Chromium screenshots of local HTML files, for tests that check what a page draws."""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import time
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


class _HoldingPage:
    """A localhost page showing `url` full-window in an iframe that keeps loading (a slow image) for `hold_s`: so
    for a live page headless Chromium's real-clock --timeout decides when the shot is taken, not the page's load
    event, which fires before a Meshcat page's websocket has drawn the scene."""

    def __init__(self, url: str, hold_s: float) -> None:
        import threading
        from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

        html = ('<html><body style="margin:0;overflow:hidden">'
                f'<iframe src="{url}" style="border:0;position:fixed;left:0;top:0;width:100%;height:100%"></iframe>'
                '<img src="/hold" style="display:none"></body></html>').encode()

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self):  # noqa: N802 (http.server's name)
                if self.path == "/hold":
                    time.sleep(hold_s)
                    self.send_response(204)
                    self.end_headers()
                    return
                self.send_response(200)
                self.send_header("Content-Type", "text/html")
                self.end_headers()
                self.wfile.write(html)

            def log_message(self, *args):
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}/"
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


def screenshot(page: Path | str, png: Path, *, size: tuple[int, int] = (800, 600), budget_ms: int = 5000,
               timeout_s: float = 60.0, attempts: int = 3) -> np.ndarray:
    """Render `page` (a file, or an http URL) headless and screenshot it.

    A file is shot after `budget_ms` of virtual time. A live http page (Meshcat's, fed over a websocket)
    is shot after `budget_ms` of real time, held open by `_HoldingPage`: on such a page the virtual clock
    stalls now and then (about 1 shot in 8 on a loaded 2-core machine, and a CI run once saw three stalls
    in a row), and the real clock alone shoots at the load event, which in CI came before the scene was drawn.
    Saves the screenshot to `png` and returns it as RGB floats in [0, 1], shape (H, W, 3). A run that
    hangs past `timeout_s` is retried up to `attempts` times in all.
    """
    import matplotlib.image

    exe = find()
    if exe is None:
        raise FileNotFoundError("chromium is not installed")
    png = Path(png)
    live = str(page).startswith(("http://", "https://"))
    holding = _HoldingPage(str(page), hold_s=budget_ms / 1000 + timeout_s) if live else None
    url = holding.url if live else Path(page).resolve().as_uri()
    clock = f"--timeout={budget_ms}" if live else f"--virtual-time-budget={budget_ms}"
    try:
        proc, err = _run(exe, url, clock, png, size, timeout_s, attempts)
    finally:
        if holding is not None:
            holding.close()
    if not png.exists():
        raise RuntimeError(f"chromium wrote no screenshot (exit {proc.returncode}): {err[-2000:]}")
    return np.asarray(matplotlib.image.imread(png))[..., :3]


def _run(exe: str, url: str, clock: str, png: Path, size: tuple[int, int], timeout_s: float, attempts: int):
    """Run headless Chromium on `url` until it writes `png` (retried on a hang); (the process, its stderr)."""
    err = ""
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
    return proc, err
