"""The camera ray inverts the projection the datasets' pixel labels come from."""
import dataclasses

import numpy as np
import torch

from learned.camera_ray import CameraRay
from learned.views import _to_pixels
from tamp.types import CameraSpec


def test_the_ray_through_a_points_pixel_at_its_height_is_the_point():
    spec = CameraSpec(target=(-0.4, 0.05, 0.2), distance=0.9, pitch=-1.0, yaw=-1.4, width=64, height=48)
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.6, -0.3, 20), rng.uniform(-0.2, 0.2, 20), rng.uniform(0.0, 0.2, 20)])
    px = torch.tensor(_to_pixels(spec, pts), dtype=torch.float32)
    back = CameraRay(spec)(px, torch.tensor(pts[:, 2:], dtype=torch.float32)).numpy()
    assert np.abs(back - pts).max() < 1e-5


def test_one_pixel_at_two_heights_gives_two_points_on_one_line_through_the_camera():
    spec = CameraSpec()
    ray = CameraRay(spec)
    px = torch.tensor([[0.2, -0.3]])
    low, high = ray(px, torch.tensor([[0.025]])), ray(px, torch.tensor([[0.075]]))
    assert torch.linalg.norm(low[0, :2] - high[0, :2]) > 0.01  # a raised point is not at the table point's xy
    origin = ray.origin
    cross = torch.linalg.cross(low[0] - origin, high[0] - origin)
    assert torch.linalg.norm(cross) < 1e-5


def test_a_config_stores_the_camera_as_json_fields():
    spec = CameraSpec(target=(0.1, 0.2, 0.3))
    fields = {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(spec).items()}
    assert CameraSpec.from_fields(fields) == spec
