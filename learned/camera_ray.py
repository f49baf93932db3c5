"""The camera's geometry inside the network: where the ray through a pixel meets a given height.

One pixel of a fixed pinhole camera is a ray; the height of the point on it fixes the point. With the
camera the training images were taken with (stored in the model's config), an object's world position is
then exact geometry from its located pixel and its read height, instead of a regression the anchor head
has to learn (which, trained on frames whose objects mostly stand on the table, read every object at table
height). The inverse of `tamp.scene.project_to_image` with the soft-argmax's pixel coordinates.
"""
from __future__ import annotations

import torch
from torch import Tensor, nn

from tamp.scene import camera_pose
from tamp.types import CameraSpec


class CameraRay(nn.Module):
    """forward(px (..., 2) in the soft-argmax's [-1, 1] coordinates, z (..., 1) world heights, m) ->
    world points (..., 3) on each pixel's ray at that height."""

    def __init__(self, spec: CameraSpec):
        super().__init__()
        X = torch.tensor(camera_pose(spec), dtype=torch.float32)
        size = torch.tensor([spec.width, spec.height], dtype=torch.float32)
        focal = 0.5 * spec.height / torch.tan(torch.tensor(0.5 * spec.fov_y))
        # not saved in state_dict: they follow from the config, so checkpoints stay as they were
        self.register_buffer("rotation", X[:3, :3].clone(), persistent=False)
        self.register_buffer("origin", X[:3, 3].clone(), persistent=False)
        self.register_buffer("size", size, persistent=False)
        self.register_buffer("focal", focal.float(), persistent=False)

    def ray_distance(self, points: Tensor, hh: int, ww: int) -> Tensor:
        """(R, hh, ww): how far (m) each of R world points (R, 3) lies from the ray of every pixel of an
        hh x ww map over the image (the soft-argmax's pixel grid)."""
        ys = torch.linspace(-1.0, 1.0, hh, device=points.device, dtype=points.dtype)
        xs = torch.linspace(-1.0, 1.0, ww, device=points.device, dtype=points.dtype)
        px = torch.stack(torch.meshgrid(xs, ys, indexing="xy"), dim=-1)  # (hh, ww, 2): x along ww, y along hh
        d = self.directions(px)
        d = d / d.norm(dim=-1, keepdim=True)                              # (hh, ww, 3) unit ray directions
        v = points[:, None, None, :] - self.origin                         # (R, 1, 1, 3) from the camera
        along = (v * d).sum(-1, keepdim=True)
        return (v - along * d).norm(dim=-1)

    def directions(self, px: Tensor) -> Tensor:
        """(..., 3): the world direction (not unit: z = 1 in the camera frame) of each pixel's ray, px (..., 2)."""
        uv = (px + 1.0) * (self.size - 1.0) / 2.0 + 0.5               # pixel coordinates (u right, v down)
        d_cam = torch.cat([(uv - self.size / 2.0) / self.focal, torch.ones_like(uv[..., :1])], dim=-1)
        return d_cam @ self.rotation.T

    def forward(self, px: Tensor, z: Tensor) -> Tensor:
        d = self.directions(px)
        s = (z - self.origin[2]) / d[..., 2:3]
        return self.origin + s * d
