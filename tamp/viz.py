"""Meshcat views of WorldStates: a static scene, a playable animation, a standalone HTML file.

Nothing is rebuilt: the illustration geometry of `world.diagram`'s SceneGraph (shapes, colours,
poses in their body frames) is drawn with Meshcat primitives, one Meshcat folder per body, and
each body's world pose comes from `world.plant` at `world.positions(q, state, park_held=False)`.
Works for any World. Meshcat servers here listen on localhost only.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatAnimation, MeshcatParams, Rgba, Role
from pydrake.math import RigidTransform

from .fileio import write_text_atomic
from .state import WorldState

Frame = tuple[float, WorldState]  # (time in seconds, state); a playback is a list with increasing times

ROOT = "/tamp"  # every object this module draws lives under this Meshcat path
CAMERA_TARGET = (0.0, 0.0, 0.0)  # where the viewer looks when the world names no `viewer_camera`
CAMERA_POSITION = (1.2, -1.2, 1.0)  # from the front right, above
DEFAULT_RGBA = (0.8, 0.8, 0.8, 1.0)

_served: list[Meshcat] = []  # live servers started by `serve`; kept alive for the process lifetime


@dataclass(frozen=True)
class Marker:
    """An event to show in a playback: at time `t` (s) a red sphere appears at the robot's tool for
    MARKER_S, and `text` is listed in the recording's caption (e.g. a re-plan and why)."""

    t: float
    text: str


MARKER_S = 1.5  # s a marker's sphere stays visible
MARKER_RGBA = (0.9, 0.1, 0.1, 0.8)
HIGHLIGHT_RGBA = (1.0, 0.05, 0.05, 1.0)  # the bodies of a collision a failure recording shows


@dataclass(frozen=True)
class _BodyGeometry:
    path: str  # Meshcat folder of the body; its transform is the body's world pose
    body: object  # pydrake RigidBody


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def make_meshcat(port: int | None = None) -> Meshcat:
    """A Meshcat server bound to localhost (the default host listens on every interface)."""
    params = MeshcatParams()
    params.host = "localhost"
    if port is not None:
        params.port = port
    return Meshcat(params)


def set_default_camera(meshcat: Meshcat, world=None) -> None:
    """Aim the viewer's camera (the world's `viewer_camera` (position, target) when it has one, else at
    the origin from the front right), and hide the ground grid (it z-fights a table top)."""
    position, target = getattr(world, "viewer_camera", None) or (CAMERA_POSITION, CAMERA_TARGET)
    meshcat.SetCameraPose(np.array(position, dtype=float), np.array(target, dtype=float))
    meshcat.SetProperty("/Grid", "visible", False)


def _add_geometry(meshcat: Meshcat, world, highlight: frozenset[str] = frozenset()) -> list[_BodyGeometry]:
    """Set every illustration geometry of the world as a Meshcat object under its body's folder; the bodies named
    in `highlight` in red (a collision's bodies)."""
    plant = world.plant
    inspector = world.diagram.scene_graph().model_inspector()
    bodies: dict[int, _BodyGeometry] = {}
    counts: dict[str, int] = {}
    for gid in inspector.GetAllGeometryIds(Role.kIllustration):
        frame_id = inspector.GetFrameId(gid)
        body = plant.GetBodyFromFrameId(frame_id)
        if body is None:  # geometry registered by some other source: skip it
            continue
        key = int(body.index())
        if key not in bodies:
            model = plant.GetModelInstanceName(body.model_instance())
            bodies[key] = _BodyGeometry(f"{ROOT}/{_safe(model)}/{_safe(body.name())}", body)
        folder = bodies[key].path
        i = counts.get(folder, 0)
        counts[folder] = i + 1
        props = inspector.GetIllustrationProperties(gid)
        rgba = props.GetPropertyOrDefault("phong", "diffuse", Rgba(*DEFAULT_RGBA)) if props else Rgba(*DEFAULT_RGBA)
        if body.name() in highlight:
            rgba = Rgba(*HIGHLIGHT_RGBA)
        path = f"{folder}/geometry_{i}"
        meshcat.SetObject(path, inspector.GetShape(gid), rgba)
        meshcat.SetTransform(path, inspector.GetPoseInFrame(gid))
    return list(bodies.values())


class _Poser:
    """Body world poses of a World at given states, from one plant context."""

    def __init__(self, world) -> None:
        self.world = world
        self.context = world.plant.CreateDefaultContext()

    def poses(self, state: WorldState, bodies: list[_BodyGeometry]) -> list[RigidTransform]:
        plant = self.world.plant
        plant.SetPositions(self.context, self.world.positions(state.q, state, park_held=False))
        return [plant.EvalBodyPoseInWorld(self.context, b.body) for b in bodies]


def _draw(meshcat: Meshcat, world, state: WorldState, highlight: frozenset[str] = frozenset()) -> list[_BodyGeometry]:
    meshcat.Delete(ROOT)
    bodies = _add_geometry(meshcat, world, highlight)
    for b, X in zip(bodies, _Poser(world).poses(state, bodies)):
        meshcat.SetTransform(b.path, X)
    set_default_camera(meshcat, world)
    return bodies


def draw_scene(meshcat: Meshcat, world, state: WorldState) -> None:
    """Draw the world at one state (replacing anything this module drew before) and aim the camera."""
    _draw(meshcat, world, state)


def _check_frames(frames: list[Frame]) -> None:
    if not frames:
        raise ValueError("a playback needs at least one (time, state) frame")
    times = [float(t) for t, _ in frames]
    if any(b < a for a, b in zip(times, times[1:])):
        raise ValueError("playback times must be increasing")


def resample(frames: list[Frame], fps: float = 30.0) -> list[int]:
    """For each animation tick k (time t0 + k/fps), the index of the latest frame at or before it."""
    _check_frames(frames)
    times = np.array([float(t) for t, _ in frames])
    n = int(np.floor((times[-1] - times[0]) * fps + 1e-9)) + 1
    ticks = times[0] + np.arange(n) / fps
    idx = np.searchsorted(times, ticks + 1e-9, side="right") - 1
    idx[-1] = len(frames) - 1  # the last tick shows the final state
    return idx.tolist()


def animate(meshcat: Meshcat, world, frames: list[Frame], fps: float = 30, *, loop: bool = True,
            markers: list[Marker] = (), highlight: frozenset[str] = frozenset()) -> None:
    """Draw the world and set a Meshcat animation of the playback, resampled at fps holding the latest frame.

    It plays on load; with `loop` it repeats, otherwise it plays once and stays on the last frame.
    """
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    ticks = resample(frames, fps)  # validates the frames
    bodies = _draw(meshcat, world, frames[0][1], frozenset(highlight))
    poser = _Poser(world)
    cache: dict[int, list[RigidTransform]] = {}
    animation = MeshcatAnimation(frames_per_second=float(fps))
    last: list[RigidTransform] | None = None
    for tick, i in enumerate(ticks):
        if i not in cache:
            cache[i] = poser.poses(frames[i][1], bodies)
        poses = cache[i]
        for j, (b, X) in enumerate(zip(bodies, poses)):
            if last is None:
                animation.SetTransform(tick, b.path, X)
            elif not last[j].IsExactlyEqualTo(X):
                # Three.js interpolates between keyframes: pin the held pose on the tick before a change.
                animation.SetTransform(tick - 1, b.path, last[j])
                animation.SetTransform(tick, b.path, X)
        last = poses
    for b, X in zip(bodies, last):  # every track ends on the final tick, so loops restart together
        animation.SetTransform(len(ticks) - 1, b.path, X)
    _add_markers(meshcat, animation, world, frames, ticks, fps, markers)
    animation.set_autoplay(True)
    animation.set_clamp_when_finished(True)
    if loop:
        animation.set_loop_mode(MeshcatAnimation.LoopMode.kLoopRepeat)
        animation.set_repetitions(1_000_000)
    else:
        animation.set_loop_mode(MeshcatAnimation.LoopMode.kLoopOnce)
    meshcat.SetAnimation(animation)


def _add_markers(meshcat: Meshcat, animation: MeshcatAnimation, world, frames: list[Frame], ticks: list[int],
                 fps: float, markers: list[Marker]) -> None:
    """Each marker as a red sphere at the tool (world.fk of the frame's q, when the world has fk), visible
    from its tick for MARKER_S."""
    from pydrake.geometry import Sphere

    times = np.array([float(t) for t, _ in frames])
    for i, m in enumerate(markers):
        path = f"{ROOT}/markers/marker_{i}"
        k = int(np.clip(np.searchsorted(times, m.t, side="right") - 1, 0, len(frames) - 1))
        state = frames[k][1]
        X = world.fk(state.q) if hasattr(world, "fk") else np.eye(4)
        meshcat.SetObject(path, Sphere(0.03), Rgba(*MARKER_RGBA))
        meshcat.SetTransform(path, RigidTransform(np.asarray(X)[:3, 3] + [0.0, 0.0, 0.05]))
        start = int(round((m.t - times[0]) * fps))
        end = min(len(ticks) - 1, start + int(MARKER_S * fps))
        animation.SetProperty(0, path, "visible", False)
        if start > 0:
            animation.SetProperty(start - 1, path, "visible", False)
        animation.SetProperty(start, path, "visible", True)
        animation.SetProperty(end, path, "visible", end == start)


def _caption(markers: list[Marker], title: str = "") -> str:
    """An HTML overlay with the title and the markers listed (escaped)."""
    import html

    head = f'<b>{html.escape(title)}</b>' if title else ""
    if markers:
        items = "".join(f"<li>{html.escape(m.text)}</li>" for m in markers)
        head += ("<br>" if title else "") + ('<b>Executed run</b> (a red sphere marks each re-plan)'
                                             f'<ol style="margin:4px 0 0 16px;padding:0">{items}</ol>')
    return ('<div id="tamp-caption" style="position:fixed;left:8px;bottom:8px;max-width:60%;padding:6px 10px;'
            f'background:rgba(255,255,255,0.85);font:13px sans-serif;z-index:10">{head}</div>')


def write_html(world, frames: list[Frame], path: str | os.PathLike, fps: float = 30, *,
               loop: bool = True, markers: list[Marker] = (), title: str = "",
               highlight: frozenset[str] = frozenset()) -> Path:
    """Write a self-contained HTML file that plays the playback offline (atomically); returns its path.
    `markers`: events (e.g. re-plans) shown as red spheres and listed in a caption; `title`: a caption line
    (e.g. that the run failed, and why) and the page's <title>; `highlight`: bodies drawn red (a collision's)."""
    import html

    path = Path(path)
    meshcat = make_meshcat()
    animate(meshcat, world, frames, fps, loop=loop, markers=markers, highlight=highlight)
    page = meshcat.StaticHtml()
    if markers or title:
        page = page.replace("<body>", "<body>" + _caption(markers, title), 1)
    if title:
        page = re.sub(r"<title>.*?</title>", lambda _: f"<title>{html.escape(title)}</title>", page, count=1,
                      flags=re.S)
    return write_text_atomic(path, page)


def serve(world, frames: list[Frame], *, port: int | None = None, fps: float = 30,
          loop: bool = True) -> str:
    """Start a live Meshcat on localhost, publish the playback, return its URL.

    The server stays alive for the rest of the process (the caller prints the URL and waits).
    """
    meshcat = make_meshcat(port)
    animate(meshcat, world, frames, fps, loop=loop)
    _served.append(meshcat)
    return meshcat.web_url()
