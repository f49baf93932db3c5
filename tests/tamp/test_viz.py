"""tamp.viz: Meshcat on localhost, animations, and a standalone HTML that really draws the scene.

The HTML checks open the file in headless Chromium (software WebGL) and look at the pixels.
"""
import re
import socket
from urllib.parse import urlparse

import numpy as np
import pytest
from matplotlib.colors import rgb_to_hsv

from tamp import viz
from tests.tamp import chromium

TABLE = (0.76, 0.65, 0.5)
RED = (0.85, 0.12, 0.12)
YELLOW = (0.95, 0.85, 0.1)
DOWN = np.diag([1.0, -1.0, -1.0])  # TCP z axis pointing at the table


def arm_at(world, xyz, q_near=(0.3, -1.33, -1.8, -0.27, 1.5, 1.6)):
    """The IK solution nearest q_near with the tool pointing straight down at xyz."""
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = DOWN, xyz
    sols = world.ik(X, q_near=np.asarray(q_near))
    assert sols, "test pose must be reachable"
    return min(sols, key=lambda q: np.linalg.norm(q - np.asarray(q_near)))


def color_mask(img: np.ndarray, rgb, hue_tol: float = 0.04, sat_tol: float = 0.25, min_value: float = 0.25):
    """Pixels whose hue and saturation match `rgb` (shading changes brightness, not hue)."""
    hsv = rgb_to_hsv(np.clip(img, 0, 1))
    h, s, _ = rgb_to_hsv(np.array(rgb, dtype=float))
    dh = np.abs(hsv[..., 0] - h)
    dh = np.minimum(dh, 1 - dh)
    return (dh < hue_tol) & (np.abs(hsv[..., 1] - s) < sat_tol) & (hsv[..., 2] > min_value)


@pytest.fixture(scope="module")
def playback(stack_world):
    """Arm lifts off, reaches down to the red block, grasps it and lifts it: 3 states over 1 s."""
    w = stack_world
    s = w.initial_state()
    red = s.object_poses["red"]
    q_high = arm_at(w, (-0.40, 0.0, 0.35))
    q_grasp = arm_at(w, red[:3, 3], q_near=q_high)
    grasp = np.linalg.inv(w.fk(q_grasp)) @ red
    held = s.with_q(q_grasp).grasped("red", grasp, 0.05)
    return [(0.0, s.with_q(q_high)), (0.5, held), (1.0, held.with_q(q_high))]


@pytest.fixture(scope="module")
def shots(stack_world, playback, tmp_path_factory):
    """Screenshots: the animation after it has finished, and single-state pages of its first and last state."""
    chromium.require("cannot screenshot the HTML")
    out = tmp_path_factory.mktemp("viz")
    pages = {"anim": viz.write_html(stack_world, playback, out / "anim.html", loop=False),
             "first": viz.write_html(stack_world, playback[:1], out / "first.html"),
             "last": viz.write_html(stack_world, [(0.0, playback[-1][1])], out / "last.html")}
    return {k: chromium.screenshot(p, out / f"{k}.png", budget_ms=5000) for k, p in pages.items()} | {"dir": out}


def test_write_html_is_self_contained_and_written_atomically(stack_world, playback, tmp_path):
    path = viz.write_html(stack_world, playback, tmp_path / "sub" / "plan.html")
    html = path.read_text()
    assert path == tmp_path / "sub" / "plan.html" and len(html) > 100_000
    assert re.search(r"<script[^>]*\bsrc=", html) is None  # meshcat's JS is inlined: plays offline
    assert [p.name for p in path.parent.iterdir()] == ["plan.html"]  # no temp file left behind


def test_html_screenshot_shows_table_and_blocks(shots):
    img = shots["anim"]
    assert img.shape == (600, 800, 3)
    n = img.shape[0] * img.shape[1]
    table, red, yellow = (color_mask(img, c).sum() for c in (TABLE, RED, YELLOW))
    assert table > 0.10 * n, f"table colour in {table} of {n} pixels: scene not drawn"
    assert red > 100, f"red block in {red} pixels"
    assert yellow > 100, f"yellow block in {yellow} pixels"
    assert img.std() > 0.05  # not a blank page


def test_animation_plays_to_the_last_state_with_the_held_block_at_the_gripper(shots):
    anim, first, last = shots["anim"], shots["first"], shots["last"]
    assert np.abs(anim - last).mean() < 0.25 * np.abs(anim - first).mean()
    rows = np.arange(anim.shape[0])[:, None]

    def red_row(img):
        m = color_mask(img, RED)
        assert m.sum() > 100
        return (rows * m).sum() / m.sum()

    assert red_row(anim) < red_row(first) - 30  # the red block was lifted (drawn higher up)


def test_make_meshcat_binds_localhost_and_animate_runs(stack_world, playback):
    meshcat = viz.make_meshcat()
    url = meshcat.web_url()
    assert urlparse(url).hostname in ("localhost", "127.0.0.1")
    with socket.create_connection(("127.0.0.1", meshcat.port()), timeout=2):
        pass
    viz.animate(meshcat, stack_world, playback, fps=30)
    assert meshcat.HasPath("/tamp/red/red") and meshcat.HasPath("/tamp/ur5_gripper/wrist_3_link")
    viz.draw_scene(meshcat, stack_world, playback[-1][1])
    assert meshcat.HasPath("/tamp/obstacle/obstacle")


def test_serve_returns_a_localhost_url_that_shows_the_playback(stack_world, playback, tmp_path):
    url = viz.serve(stack_world, playback, loop=False)
    assert urlparse(url).hostname in ("localhost", "127.0.0.1") and urlparse(url).port
    chromium.require("cannot screenshot the live page")
    img = chromium.screenshot(url, tmp_path / "live.png", budget_ms=4000, timeout_s=15, attempts=3)
    assert color_mask(img, TABLE).sum() > 0.10 * img.shape[0] * img.shape[1]
    assert color_mask(img, RED).sum() > 100


def test_resample_holds_the_latest_frame(playback):
    frames = [(0.0, playback[0][1]), (0.1, playback[1][1]), (0.25, playback[2][1])]
    assert viz.resample(frames, fps=10) == [0, 1, 2]
    assert viz.resample(frames, fps=20) == [0, 0, 1, 1, 1, 2]
    with pytest.raises(ValueError):
        viz.resample(frames[::-1])
    with pytest.raises(ValueError):
        viz.resample([])


class _RecordingMeshcat:
    """Records what is drawn: {path: rgba} of every object set."""

    def __init__(self) -> None:
        self.colours: dict[str, tuple] = {}

    def SetObject(self, path, shape, rgba) -> None:  # noqa: N802 - Meshcat's name
        self.colours[path] = (rgba.r(), rgba.g(), rgba.b(), rgba.a())

    def SetTransform(self, path, X) -> None:  # noqa: N802
        pass


def test_highlighted_bodies_are_drawn_red_and_the_others_in_their_own_colour(stack_world):
    """A collision's bodies (here a finger and the obstacle) are drawn HIGHLIGHT_RGBA; every other body keeps its
    colour (a block its own)."""
    meshcat = _RecordingMeshcat()
    viz._add_geometry(meshcat, stack_world, frozenset({"left_finger", "obstacle"}))
    red = {p for p, c in meshcat.colours.items() if c == viz.HIGHLIGHT_RGBA}
    assert red and all("/left_finger/" in p or "/obstacle/" in p for p in red)
    assert any("/left_finger/" in p for p in red) and any("/obstacle/" in p for p in red)
    plain = _RecordingMeshcat()
    viz._add_geometry(plain, stack_world)
    assert not any(c == viz.HIGHLIGHT_RGBA for c in plain.colours.values()) and len(plain.colours) == len(meshcat.colours)
