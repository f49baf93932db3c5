"""Inference reads each mode of an object's heatmap apart, at the heights objects rest at, and a ranked sampler
asked again gives its next proposals."""
import dataclasses

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from learned.config import LOCATE_MODES, get_config  # noqa: E402
from learned.layers import SpatialSoftArgmax  # noqa: E402
from learned.model import EXCLUDE_RADIUS_M, LEVEL_CHOICES, GoalPredictor  # noqa: E402
from learned.proposals import SAME_MODE_WEIGHT, same_mode_discount  # noqa: E402
from tamp import protocol  # noqa: E402
from tamp.types import CameraSpec  # noqa: E402

S = 16


def _pixel(i: int) -> float:
    return -1.0 + 2.0 * i / (S - 1)


def _two_blobs(strong=(3, 4), weak=(11, 12), gap=4.0) -> torch.Tensor:
    """Logits (1, 1, S, S): a strong peak at pixel (row, col) `strong`, one `gap` lower at `weak`."""
    x = torch.full((1, 1, S, S), -20.0)
    x[0, 0, strong[0], strong[1]] = 0.0
    x[0, 0, weak[0], weak[1]] = -gap
    return x


def test_the_whole_maps_expectation_lands_between_two_modes_and_each_mode_is_read_apart():
    sa = SpatialSoftArgmax()
    x = _two_blobs(gap=1.0)
    with torch.no_grad():
        whole = sa(x)[0]
        where, mass = sa.modes(x, 2)
    assert where.shape == (1, 2, 2) and mass.shape == (1, 2)
    # the expectation is between the blobs: on neither
    assert _pixel(4) < float(whole[0]) < _pixel(12) and _pixel(3) < float(whole[1]) < _pixel(11)
    # each mode is its own blob, the stronger first, with its share of the map
    assert torch.allclose(where[0, 0], torch.tensor([_pixel(4), _pixel(3)]), atol=1e-4)
    assert torch.allclose(where[0, 1], torch.tensor([_pixel(12), _pixel(11)]), atol=1e-4)
    p = float(1.0 / (1.0 + np.exp(-1.0)))
    assert torch.allclose(mass[0].detach(), torch.tensor([p, 1 - p]), atol=1e-3)


def test_a_modes_expectation_is_its_own_window_of_a_spread_blob():
    sa = SpatialSoftArgmax()
    x = torch.full((1, 1, S, S), -20.0)
    x[0, 0, 5, 5], x[0, 0, 5, 6] = 0.0, 0.0  # one blob over two pixels: its centre between them
    with torch.no_grad():
        where, mass = sa.modes(x, 1)
    assert torch.allclose(where[0, 0], torch.tensor([(_pixel(5) + _pixel(6)) / 2, _pixel(5)]), atol=1e-4)
    assert float(mass[0, 0]) == pytest.approx(1.0, abs=1e-4)


def _camera_model():
    cfg = get_config("tiny", object_height=True, camera_anchor=True, camera=dataclasses.asdict(CameraSpec()),
                     frame_fit=True)
    return GoalPredictor(cfg).eval()


def test_imagining_at_modes_gives_each_row_modes_times_its_hypotheses_scored_by_mode():
    model = _camera_model()
    cfg = model.cfg
    s = cfg.image_size
    with torch.no_grad():
        h, skips = model.encode(torch.rand(1, 3, s, s), torch.rand(1, 6), torch.rand(1, 1), torch.zeros(1, dtype=torch.long))
        action = torch.tensor([1, 2, 3])
        out = model.imagine(h, skips, torch.rand(1, 6), action, None, images=False, heatmap_logp=False, modes=LOCATE_MODES)
        arm, score, image = model.scored_poses(out, 3)
        assert arm.shape == (3, LOCATE_MODES * cfg.n_hypotheses, cfg.arm_dim) and image is None
        plain = model.imagine(h, skips, torch.rand(1, 6), action, None, images=False, heatmap_logp=False)
        assert model.scored_poses(plain, 3)[0].shape == (3, cfg.n_hypotheses, cfg.arm_dim)
        # the modes' masses of a row sum to at most one, and scale the row's scores
        masses = out["mode_mass"].view(3, LOCATE_MODES)
        assert bool(torch.all(masses.sum(1) <= 1 + 1e-5)) and bool(torch.all(masses >= 0))
        # each mode's hypotheses are scored V(h') x p(hypothesis) x that mode's mass: the scores, divided by the
        # unscaled ones, are the masses, mode by mode
        unscaled = out["value_next"] * torch.softmax(out["confidence_logits"], dim=-1)
        ratio = (score.view(3, LOCATE_MODES, cfg.n_hypotheses) / unscaled.view(3, LOCATE_MODES, cfg.n_hypotheses))
        assert torch.allclose(ratio, masses[:, :, None].expand_as(ratio), atol=1e-5)


def test_at_rest_levels_each_mode_is_imagined_at_the_two_levels_nearest_its_height_reading():
    model = _camera_model()
    reading = torch.tensor([[0.026], [0.051], [0.2]]) / model.cfg.height_unit
    levels = torch.tensor([0.025, 0.075, 0.125])
    chosen, weight = model._at_levels(reading, levels)
    z = chosen * model.cfg.height_unit
    assert z.shape == (3, LEVEL_CHOICES)
    assert torch.allclose(z[0], torch.tensor([0.025, 0.075])) and float(weight[0, 0]) > 0.9
    assert torch.allclose(z[1], torch.tensor([0.075, 0.025])) and abs(float(weight[1, 0] - weight[1, 1])) < 0.1
    assert torch.allclose(z[2], torch.tensor([0.125, 0.075]))
    assert torch.allclose(weight.sum(1), torch.ones(3))
    s = model.cfg.image_size
    with torch.no_grad():
        h, skips = model.encode(torch.rand(1, 3, s, s), torch.rand(1, 6), torch.rand(1, 1), torch.zeros(1, dtype=torch.long))
        out = model.imagine(h, skips, torch.rand(1, 6), torch.tensor([1, 2]), None, images=False, heatmap_logp=False,
                            modes=LOCATE_MODES, levels=levels)
    assert out["arm"].shape[0] == 2 * LOCATE_MODES * LEVEL_CHOICES
    # every anchor stands at one of the levels, on its pixel's ray
    assert bool(torch.all(torch.min((out["anchor"][:, 2:3] - levels[None]).abs(), dim=1).values < 1e-5))
    assert torch.allclose(out["anchor"], model.camera_ray(out["target"][:, :2], out["anchor"][:, 2:]), atol=1e-5)


def test_a_modes_later_hypotheses_are_discounted_so_the_next_mode_comes_before_its_third():
    score = np.array([[0.9, 0.8, 0.7, 0.05, 0.04]])
    modes = np.array([0, 0, 0, 1, 1])
    d = same_mode_discount(score, modes)
    assert np.allclose(d, [[1, SAME_MODE_WEIGHT, SAME_MODE_WEIGHT ** 2, 1, SAME_MODE_WEIGHT]])
    ranked = np.argsort(-(score * d)[0], kind="stable")
    assert list(ranked[:3]) == [0, 1, 3]


class _Ranked:
    ranked = True

    def __init__(self):
        self.skips = []

    def propose(self, obs, action, k, skip=0):
        self.skips.append(skip)
        return [protocol.GoalProposal(np.eye(4), 0.0, 1.0 - (skip + i) / 100) for i in range(k)]


class _Fresh:
    def propose(self, obs, action, k):
        return [protocol.GoalProposal(np.eye(4), 0.0, 0.5)] * k


def test_the_protocol_passes_skip_only_to_ranked_samplers():
    ranked, fresh = _Ranked(), _Fresh()
    assert len(protocol.propose(ranked, None, "a", 4, None, skip=8)) == 4 and ranked.skips == [8]
    assert len(protocol.propose(fresh, None, "a", 4, None, skip=8)) == 4  # no skip= for a fresh-drawing sampler
    protocol.propose(ranked, None, "a", 4, None)
    assert ranked.skips == [8, 0]


def test_an_excluded_point_is_no_mode_of_the_object():
    """A place's target is never the block in the hand: the pixels on rays through an excluded point leave the
    object's heatmap before its modes are read, so the modes move off it; a far point changes nothing."""
    model = _camera_model()
    s = model.cfg.image_size
    with torch.no_grad():
        h, skips = model.encode(torch.rand(1, 3, s, s), torch.rand(1, 6), torch.rand(1, 1), torch.zeros(1, dtype=torch.long))
        action, ee = torch.tensor([1]), torch.rand(1, 6)
        kw = dict(images=False, heatmap_logp=False, modes=LOCATE_MODES)
        free = model.imagine(h, skips, ee, action, None, **kw)
        first = free["target"][0, :2]  # the strongest mode's pixel, and a point on its ray
        point = model.camera_ray(first[None], torch.tensor([[0.05]]))
        held = model.imagine(h, skips, ee, action, None, exclude=point, **kw)
        far = model.imagine(h, skips, ee, action, None, exclude=torch.tensor([[0.0, 0.0, -1000.0]]), **kw)
    assert torch.allclose(far["target"], free["target"]) and torch.allclose(far["mode_mass"], free["mode_mass"])
    moved = held["target"][:, :2]
    dist = model.camera_ray.ray_distance(point, s, s)[0]
    for m in moved:  # each mode left is off the excluded point's rays
        col, row = ((m + 1) * (s - 1) / 2).round().long().tolist()
        assert float(dist[row, col]) >= 0.9 * EXCLUDE_RADIUS_M
