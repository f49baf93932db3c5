"""Where a frame's objects are as the network's heads see them: each label's reference object (its pixel,
world position and yaw) and every object for the per-object heads, with what an object's domain says of
which objects are seen and what they stand on (`LearnedHooks.visible_objects` / `column_foot`)."""
from __future__ import annotations

import re
from typing import Any

import numpy as np

from tamp.scene import project_to_image
from tamp.types import CameraSpec

VIEW_SLOTS = 4        # of a frame's seen objects, a training frame keeps this many (drawn per frame), for the yaw head
DEFAULT_SLOTS = 12    # objects per frame object_views returns when no domain hooks are given (LearnedHooks' default)

_REFERENCE = re.compile(r"\((?:[a-z_]+=)?([^)=]+)\)")


def reference_object(label: str) -> str | None:
    """The object a label's goal is defined by: "pick(red):align" -> red, "place(on=blue):..." -> blue."""
    m = _REFERENCE.search(label)
    return m.group(1) if m else None


def object_names(vocab: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """The objects the vocabulary names, in order of first mention (the order of the stored object poses)."""
    names: list[str] = []
    for label in vocab:
        name = reference_object(label)
        if name is not None and name not in names:
            names.append(name)
    return tuple(names)


def reference_index(labels: np.ndarray, vocab: tuple[str, ...]) -> np.ndarray:
    """Each label's reference object as an index into the vocabulary's objects (`object_names`, the
    order of the stored object poses), -1 where the label has none; labels (N,) indices into vocab."""
    names = object_names(vocab)
    return np.array([names.index(r) if (r := reference_object(l)) in names else -1 for l in vocab],
                    np.int64)[labels]


def reference_pixels(poses: np.ndarray, labels: np.ndarray, vocab: tuple[str, ...],
                     camera: CameraSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where each label's reference object is in its start image, in the soft-argmax's [-1, 1]
    coordinates (pixel centres at -1 + 2 i / (S - 1)), whether it has one and it is in view, and
    where it is in the world (its centre, (N, 3)).

    poses (N, n_objects, 4, 4) world poses; labels (N,) indices into vocab.
    """
    ref = reference_index(labels, vocab)
    valid = ref >= 0
    centres = poses[np.arange(len(labels)), np.maximum(ref, 0), :3, 3]
    norm = to_pixels(camera, centres)
    valid &= np.all(np.abs(norm) <= 1.0, axis=1)
    return norm.astype(np.float32), valid.astype(np.float32), centres.astype(np.float32)


def to_pixels(camera: CameraSpec, points: np.ndarray) -> np.ndarray:
    """World points (N, 3) in the image, in the soft-argmax's [-1, 1] coordinates (pixel centres at -1 + 2 i / (S - 1))."""
    uv = project_to_image(camera, points) - 0.5 if len(points) else np.zeros((0, 2))
    size = np.array([camera.width, camera.height], float)
    return -1.0 + 2.0 * uv / (size - 1.0)


def reference_yaws(poses: np.ndarray, labels: np.ndarray, vocab: tuple[str, ...]) -> np.ndarray:
    """The world yaw (rad) of each label's reference object, (N,) (0 where it has none); poses
    (N, n_objects, 4, 4), labels (N,) indices into vocab, as in reference_pixels."""
    ref = reference_index(labels, vocab)
    R = poses[np.arange(len(labels)), np.maximum(ref, 0), :2, :2]
    return np.nan_to_num(np.arctan2(R[:, 1, 0], R[:, 0, 0])).astype(np.float32)


def _visible(poses: np.ndarray, hooks: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The domain's visible_objects, or (no hook) every present object seen where its pose puts it."""
    if hooks is not None and hooks.visible_objects is not None:
        return hooks.visible_objects(poses)
    centres = poses[:, :, :3, 3]
    present = np.all(np.isfinite(centres), axis=-1)
    R = np.nan_to_num(poses[:, :, :2, :2])
    return np.where(present[..., None], centres, 0.0), np.arctan2(R[..., 1, 0], R[..., 0, 0]), present


def column_feet(poses: np.ndarray, ref: np.ndarray, hooks: Any = None) -> np.ndarray:
    """The centre (N, 3) of what each reference object stands on at the bottom (the domain's column_foot;
    without one, the object itself). poses (N, n_objects, 4, 4), ref (N,) object indices (negative: none;
    its row is the first object's)."""
    if hooks is not None and hooks.column_foot is not None:
        return hooks.column_foot(poses, ref)
    return poses[np.arange(len(ref)), np.maximum(ref, 0), :3, 3]


def object_views(poses: np.ndarray, camera: CameraSpec, hooks: Any = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every object of each frame as the yaw and height heads see it: its pixel ([-1, 1] soft-argmax
    coordinates, (N, M, 2)), its world yaw (N, M), whether it is there, in view and seen (the domain's
    visible_objects) (N, M), and its centre (N, M, 3); M the domain's object_slots; poses
    (N, n_objects, 4, 4), NaN for an absent object; hooks the domain's LearnedHooks (None: DEFAULT_SLOTS
    slots, every present object seen)."""
    slots = hooks.object_slots if hooks is not None else DEFAULT_SLOTS
    n, m = poses.shape[:2]
    px = np.zeros((n, slots, 2), np.float32)
    yaw = np.zeros((n, slots), np.float32)
    valid = np.zeros((n, slots), np.float32)
    xyz = np.zeros((n, slots, 3), np.float32)
    m = min(m, slots)
    if n == 0 or m == 0:
        return px, yaw, valid, xyz
    c, yaws, seen = _visible(poses[:, :m], hooks)
    norm = to_pixels(camera, c.reshape(-1, 3)).reshape(n, m, 2)
    px[:, :m] = norm
    yaw[:, :m] = yaws
    valid[:, :m] = seen & np.all(np.abs(norm) <= 1.0, axis=-1)
    xyz[:, :m] = c
    return px, yaw, valid, xyz


def keep_some(px: np.ndarray, yaw: np.ndarray, valid: np.ndarray, count: int, seed: int, *more: np.ndarray
              ) -> tuple[np.ndarray, ...]:
    """object_views' columns (px, yaw, valid, then any more, e.g. the centres) cut to `count` slots per
    frame, valid objects first, drawn at random (seeded) when a frame has more: the per-object terms then
    cost `count` crops a frame, not every slot."""
    keys = np.random.default_rng(seed).random(valid.shape)
    order = np.argsort(np.where(valid > 0, keys, 2.0), axis=1, kind="stable")[:, :count]
    take = lambda a: np.take_along_axis(a, order if a.ndim == 2 else order[..., None], axis=1)
    return tuple(take(a) for a in (px, yaw, valid, *more))
