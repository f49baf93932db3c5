"""What the learned model's per-object heads see of stacked blocks (numpy only): which blocks a camera
sees from above (a block under another is covered) and the foot of a block's column. The shared learned
code reaches these through `LearnedHooks.visible_objects` / `column_foot`, so it knows no block geometry."""
from __future__ import annotations

import numpy as np

OBJECT_SLOTS = 12     # blocks per frame the per-block heads are shown (padded; invalid beyond a world's count)
COVER_XY = 0.035      # m: a block with another one's centre this close in xy ...
COVER_Z = 0.02        # ... and this much higher is covered: its own top face is not seen
HEIGHT_UNIT = 0.05    # m: a block's size, the unit the height head reads z in


def visible_objects(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each block's centre (N, m, 3; 0 where absent), world yaw (N, m) and whether it is there and not
    covered by another block (N, m) bool; poses (N, m, 4, 4), NaN for an absent block."""
    centres = poses[:, :, :3, 3]
    present = np.all(np.isfinite(centres), axis=-1)
    c = np.where(present[..., None], centres, 0.0)
    gap = np.linalg.norm(c[:, :, None, :2] - c[:, None, :, :2], axis=-1)          # (N, m, m): i to j
    above = (c[:, None, :, 2] - c[:, :, None, 2]) > COVER_Z                       # j higher than i
    covered = np.any((gap < COVER_XY) & above & present[:, None, :], axis=2)
    R = np.nan_to_num(poses[:, :, :2, :2])
    return c, np.arctan2(R[..., 1, 0], R[..., 0, 0]), present & ~covered


def column_foot(poses: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The centre (N, 3) of the lowest block in each reference block's column (within COVER_XY in xy, not
    higher than it): the block itself when it stands on the table. Seen together with the block's own
    pixel, it tells how high the block stands, which one pixel cannot. poses (N, n_objects, 4, 4),
    ref (N,) object indices (negative: none; its row is the first object's)."""
    n = len(ref)
    rows = np.arange(n)
    own = poses[rows, np.maximum(ref, 0), :3, 3]
    c = poses[:, :, :3, 3]
    below = (np.linalg.norm(c[:, :, :2] - own[:, None, :2], axis=-1) < COVER_XY) & (c[:, :, 2] <= own[:, None, 2] + 1e-6)
    z = np.where(below, c[:, :, 2], np.inf)          # NaN (absent) compares False: never below
    lowest = np.argmin(z, axis=1)
    return np.where(np.isfinite(z[rows, lowest])[:, None], c[rows, lowest], own)


def rest_heights(problem) -> np.ndarray:
    """The heights (world z of a block's centre, m) a block of the problem can rest at: on the table or a
    surface, or on a column of n blocks there (n below the problem's block count), for each block height."""
    tops = {problem.table.top_z, *(s.top_z for s in problem.surfaces)}
    heights = {float(b.dims[2]) for b in problem.blocks}
    n = len(problem.blocks)
    return np.array(sorted({t + (i + 0.5) * h for t in tops for h in heights for i in range(n)}))
