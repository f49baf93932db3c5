"""The camera ray inverts the projection the datasets' pixel labels come from."""
import dataclasses

import numpy as np
import torch

from learned.camera_ray import CameraRay
from learned.views import to_pixels
from tamp.types import CameraSpec


def test_the_ray_through_a_points_pixel_at_its_height_is_the_point():
    spec = CameraSpec(target=(-0.4, 0.05, 0.2), distance=0.9, pitch=-1.0, yaw=-1.4, width=64, height=48)
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.6, -0.3, 20), rng.uniform(-0.2, 0.2, 20), rng.uniform(0.0, 0.2, 20)])
    px = torch.tensor(to_pixels(spec, pts), dtype=torch.float32)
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


def test_a_points_distance_to_each_pixels_ray_is_zero_at_its_own_pixel():
    spec = CameraSpec(target=(-0.4, 0.05, 0.2), distance=0.9, pitch=-1.0, yaw=-1.4, width=64, height=64)
    ray = CameraRay(spec)
    pts = torch.tensor([[-0.45, 0.1, 0.1], [-0.35, -0.1, 0.03]])
    dist = ray.ray_distance(pts, 64, 64)
    assert dist.shape == (2, 64, 64)
    px = torch.tensor(to_pixels(spec, pts.numpy()), dtype=torch.float32)
    for i in range(2):  # the nearest pixel centre's ray passes within half a pixel's footprint of the point
        col, row = ((px[i] + 1) * 63 / 2).round().long().tolist()
        assert float(dist[i, row, col]) < 0.01 and float(dist[i].min()) == float(dist[i, row, col])
    far = ray.ray_distance(torch.tensor([[0.0, 0.0, -1000.0]]), 64, 64)
    assert float(far.min()) > 1.0  # the far point excludes nothing
