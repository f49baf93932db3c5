"""GoalPredictor: shapes over the paper's knobs, dropout/eval determinism, skips, overfitting, save/load."""
import dataclasses
import json
import math

import pytest

torch = pytest.importorskip("torch")

from learned.config import PRESETS, ModelConfig, get_config  # noqa: E402
from learned.loss import mhp_loss  # noqa: E402
from learned.model import GoalPredictor, count_parameters, load_checkpoint, save_checkpoint  # noqa: E402
from tamp.types import CameraSpec  # noqa: E402


def _inputs(cfg, b=2, seed=0):
    g = torch.Generator().manual_seed(seed)
    s, n_l = cfg.image_size, cfg.num_labels
    return dict(image=torch.rand(b, 3, s, s, generator=g), ee=torch.rand(b, 6, generator=g) * 2 - 1,
                gripper=torch.rand(b, 1, generator=g), prev_label=torch.randint(0, n_l, (b,), generator=g),
                action=torch.randint(0, n_l, (b,), generator=g))


def _fixed_noise(cfg, b=2):
    return torch.full((b, cfg.noise_dim), 0.5) if cfg.noise_dim else None


# ---- config --------------------------------------------------------------------------------------

def test_presets_and_json_round_trip():
    assert PRESETS["paper"].filters == 64 and PRESETS["paper"].kernel_size == 5
    assert PRESETS["paper"].h_dim == 128 and PRESETS["paper"].transform_dim == 128
    assert PRESETS["paper"].state_dense == 64
    assert get_config() == PRESETS["fast"]
    cfg = get_config("fast", n_hypotheses=8, skips=False, noise_dim=0)
    assert (cfg.n_hypotheses, cfg.skips, cfg.noise_dim) == (8, False, 0)
    back = ModelConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert back == cfg
    with pytest.raises(ValueError):
        ModelConfig.from_dict({**cfg.to_dict(), "bogus": 1})
    older = {k: v for k, v in cfg.to_dict().items() if k not in ("frame_fit", "w_anchor")}
    with pytest.raises(ValueError, match="lacks the field[(]s[)] frame_fit, w_anchor: written by an older version"):
        ModelConfig.from_dict(older)
    # a field added with the value that keeps an older checkpoint's behaviour is filled in
    from learned.config import FILLED_IN
    before = {k: v for k, v in cfg.to_dict().items() if k not in FILLED_IN}
    assert ModelConfig.from_dict(before) == cfg.replace(**FILLED_IN)
    with pytest.raises(ValueError):
        get_config("tiny", image_size=48)
    with pytest.raises(KeyError):
        get_config("nope")


# ---- shapes --------------------------------------------------------------------------------------

@pytest.mark.parametrize("n_h", [1, 4, 8])
@pytest.mark.parametrize("noise_dim", [0, 32])
@pytest.mark.parametrize("skips", [True, False])
def test_output_shapes(n_h, noise_dim, skips):
    torch.manual_seed(0)
    cfg = get_config("tiny", n_hypotheses=n_h, noise_dim=noise_dim, skips=skips)
    model = GoalPredictor(cfg)
    b, s, n_l = 2, cfg.image_size, cfg.num_labels
    out = model(**_inputs(cfg, b))
    assert s == 64
    assert out["image"].shape == (b, n_h, 3, s, s)
    assert out["arm"].shape == (b, n_h, 6)
    assert out["gripper"].shape == (b, n_h, 1)
    assert out["label_logits"].shape == (b, n_h, n_l)
    assert out["value"].shape == (b,)
    assert out["prior_logits"].shape == (b, n_l)
    assert out["h"].shape == (b, cfg.h_dim)
    assert out["h_next"].shape == (b, n_h, cfg.h_dim)
    assert out["value_next"].shape == (b, n_h)
    for k in ("image", "gripper", "value", "value_next"):
        assert 0.0 <= out[k].min().item() and out[k].max().item() <= 1.0
    assert out["h"].abs().max().item() <= 1.0          # soft-argmax keypoints
    if noise_dim:
        assert out["noise"].shape == (b, noise_dim)
    else:
        assert out["noise"] is None


@pytest.mark.parametrize("overrides", [dict(light_output=False), dict(image_size=32), dict(image_size=16),
                                       dict(norm="batch"), dict(norm="none", extra_convs=1, kernel_size=5),
                                       dict(residual_transform=False, spatial_dropout=False),
                                       dict(frame_fit=False, object_anchor=True, target_keypoints=4)])
def test_structural_variants(overrides):
    torch.manual_seed(0)
    cfg = get_config("tiny", **overrides)
    out = GoalPredictor(cfg)(**_inputs(cfg))
    assert out["image"].shape == (2, cfg.n_hypotheses, 3, cfg.image_size, cfg.image_size)


def test_pieces_compose_to_forward_and_value_of_transformed():
    torch.manual_seed(0)
    cfg = get_config("tiny")
    model = GoalPredictor(cfg).eval()
    x, z = _inputs(cfg), _fixed_noise(cfg)
    with torch.no_grad():
        out = model(**x, noise=z)
        h, skips = model.encode(x["image"], x["ee"], x["gripper"], x["prev_label"])
        h_next = model.transform(h, x["action"], z, f_full=skips[2])
        target, _ = model.locate(skips[2], x["action"])
        dec = model.decode(h_next, skips, target)
        assert torch.allclose(h, out["h"]) and torch.allclose(h_next, out["h_next"])
        assert torch.allclose(dec["image"], out["image"]) and torch.allclose(target, out["target"])
        assert torch.allclose(model.value_of_transformed(out["h_next"]), out["value_next"])
        assert torch.allclose(model.value_of_transformed(out["h"]), out["value"])
        # per-hypothesis noise (B, N, D) equal to the shared one gives the same result
        zz = z[:, None].expand(-1, cfg.n_hypotheses, -1)
        assert torch.allclose(model(**x, noise=zz)["image"], out["image"])


# ---- stochasticity ------------------------------------------------------------------------------

def test_dropout_in_train_deterministic_in_eval():
    torch.manual_seed(0)
    cfg = get_config("tiny", dropout=0.25)
    model = GoalPredictor(cfg)
    x, z = _inputs(cfg), _fixed_noise(cfg)
    model.train()
    a, b = model(**x, noise=z), model(**x, noise=z)
    assert not torch.allclose(a["image"], b["image"])
    model.eval()
    with torch.no_grad():
        a, b = model(**x, noise=z), model(**x, noise=z)
        for k in ("image", "arm", "gripper", "label_logits", "value", "prior_logits", "h_next"):
            assert torch.equal(a[k], b[k]), k
        # the noise input matters (sampled when None)
        c = model(**x, noise=torch.zeros_like(z))
        assert not torch.allclose(a["h_next"], c["h_next"])
        d, e = model(**x), model(**x)
        assert not torch.allclose(d["h_next"], e["h_next"])


def test_hypotheses_differ():
    torch.manual_seed(0)
    cfg = get_config("tiny", n_hypotheses=4)
    model = GoalPredictor(cfg).eval()
    with torch.no_grad():
        out = model(**_inputs(cfg), noise=_fixed_noise(cfg))
    for i in range(1, cfg.n_hypotheses):
        assert (out["arm"][:, 0] - out["arm"][:, i]).abs().max() > 1e-4
        assert (out["image"][:, 0] - out["image"][:, i]).abs().max() > 1e-5


def test_skips_off_has_no_skip_params():
    on = GoalPredictor(get_config("tiny", skips=True))
    off = GoalPredictor(get_config("tiny", skips=False))
    assert count_parameters(off) < count_parameters(on)
    on_names = {n for n, _ in on.named_parameters()}
    off_names = {n for n, _ in off.named_parameters()}
    skip_names = on_names - off_names
    assert skip_names and all("conv_s" in n or "skip_rgb" in n for n in skip_names)
    assert not any("conv_s" in n or "skip_rgb" in n for n in off_names)
    assert off_names < on_names


# ---- training ------------------------------------------------------------------------------------

def test_tiny_model_overfits_a_fixed_batch():
    torch.manual_seed(0)
    cfg = get_config("tiny", dropout=0.0, image_size=32)
    model = GoalPredictor(cfg)
    b, s, n_l = 4, cfg.image_size, cfg.num_labels
    g = torch.Generator().manual_seed(1)
    x = _inputs(cfg, b, seed=1)
    x["image"] = x["image"] * 0.3 + 0.2
    goal = x["image"].clone()                     # goal = scene with a red block moved in
    for i in range(b):
        r, c = 4 + 5 * i, 20 - 4 * i
        goal[i, :, r:r + 6, c:c + 6] = torch.tensor([0.9, 0.1, 0.1])[:, None, None]
    target = dict(image=goal, arm=torch.rand(b, 6, generator=g) * 2 - 1, gripper=torch.rand(b, 1, generator=g),
                  label=torch.randint(0, n_l, (b,), generator=g), success=torch.tensor([1.0, 0.0, 1.0, 0.0]),
                  action_label=torch.randint(0, n_l, (b,), generator=g))
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    first = first_img = None
    for _ in range(200):
        loss, parts = mhp_loss(model(**x), target, cfg)
        opt.zero_grad()
        loss.backward()
        opt.step()
        if first is None:
            first, first_img = loss.item(), parts["image"].item()
    assert loss.item() < first / 5
    assert parts["image"].item() < first_img / 3


# ---- persistence ---------------------------------------------------------------------------------

def test_save_load_round_trip(tmp_path):
    torch.manual_seed(0)
    cfg = get_config("tiny", n_hypotheses=3, noise_dim=6)
    model = GoalPredictor(cfg)
    opt = torch.optim.Adam(model.parameters(), lr=1e-2)
    x = _inputs(cfg)
    for _ in range(3):   # move off the init so the check is not trivial
        out = model(**x)
        out["image"].mean().backward()
        opt.step()
        opt.zero_grad()
    model.eval()
    z = _fixed_noise(cfg)
    with torch.no_grad():
        ref = model(**x, noise=z)

    # state_dict + config JSON
    (tmp_path / "config.json").write_text(json.dumps(cfg.to_dict()))
    torch.save(model.state_dict(), tmp_path / "weights.pt")
    clone = GoalPredictor(ModelConfig.from_dict(json.loads((tmp_path / "config.json").read_text())))
    clone.load_state_dict(torch.load(tmp_path / "weights.pt", weights_only=True))
    clone.eval()
    # single-file checkpoint helper
    save_checkpoint(model, tmp_path / "ckpt.pt", step=3)
    loaded, ckpt = load_checkpoint(tmp_path / "ckpt.pt")
    assert ckpt["step"] == 3 and loaded.cfg == cfg
    with torch.no_grad():
        for m in (clone, loaded):
            out = m(**x, noise=z)
            for k in ("image", "arm", "gripper", "label_logits", "value", "prior_logits", "h", "h_next",
                      "value_next"):
                assert torch.equal(out[k], ref[k]), k


def test_the_object_yaw_head_crops_the_features_around_the_located_pixel():
    from learned.layers import ObjectYaw

    cfg = get_config("tiny", object_yaw=True)
    head = ObjectYaw(cfg)
    s = cfg.image_size
    f = torch.zeros(1, cfg.filters, s, s)
    f[0, 0, 20, 41] = 1.0  # row (y) 20, column (x) 41
    where = torch.tensor([[-1 + 2 * 41 / (s - 1), -1 + 2 * 20 / (s - 1)], [-1 + 2 * 43 / (s - 1), -1 + 2 * 20 / (s - 1)]])
    crop = head.crop(f, where)
    c = ObjectYaw.CROP // 2
    assert crop.shape == (2, cfg.filters, ObjectYaw.CROP, ObjectYaw.CROP)
    assert crop[0, 0, c, c] == pytest.approx(1.0, abs=1e-4) and crop[0, 0].sum() == pytest.approx(1.0, abs=1e-4)
    assert crop[1, 0, c, c - 2] == pytest.approx(1.0, abs=1e-4)  # the crop moved 2 px right: the hot pixel sits 2 px left
    assert head(f, where).shape == (2, 2)


def test_the_yaw_head_at_many_pixels_matches_one_crop_per_pixel():
    cfg = get_config("tiny", object_yaw=True, w_block_yaw=1.0)
    model = GoalPredictor(cfg).eval()
    b, m = 2, 3
    f = torch.rand(b, cfg.filters, cfg.image_size, cfg.image_size)
    where = torch.rand(b, m, 2) * 1.6 - 0.8
    many = model.object_yaw.at_many(f, where)
    one = torch.stack([torch.stack([model.object_yaw(f[i:i + 1], where[i, j:j + 1])[0] for j in range(m)])
                       for i in range(b)])
    assert many.shape == (b, m, 2) and torch.allclose(many, one, atol=1e-5)
    out = model(**_inputs(cfg, b), noise=_fixed_noise(cfg, b), blocks_px=where)
    assert out["blocks_yaw"].shape == (b, m, 2)


def test_a_height_head_feeds_the_anchor_and_reads_every_block_it_is_given():
    cfg = get_config("tiny", object_height=True)
    model = GoalPredictor(cfg).eval()
    assert model.anchor[0].in_features == 3  # the first keypoint's pixel and the height there
    assert GoalPredictor(get_config("tiny")).object_height is None  # off by default: older checkpoints load
    b, m = 2, 3
    where = torch.rand(b, m, 2) * 1.6 - 0.8
    out = model(**_inputs(cfg, b), noise=_fixed_noise(cfg, b), blocks_px=where)
    assert out["anchor"].shape == (b, 3)
    assert out["blocks_height"].shape == (b, m) and out["blocks_anchor"].shape == (b, m, 3)
    # the anchor at a block: z is the height read there, x and y the anchor head on (its pixel, that height in units)
    h = out["blocks_height"][0, 1].reshape(1, 1)
    assert out["blocks_anchor"][0, 1, 2].item() == pytest.approx(h.item(), abs=1e-6)
    xy = model.anchor(torch.cat([where[0, 1:2], h / cfg.height_unit], dim=-1))[0]
    assert torch.allclose(out["blocks_anchor"][0, 1, :2], xy, atol=1e-5)
    with pytest.raises(ValueError, match="object_anchor"):
        get_config("tiny", object_height=True, object_anchor=False)


def test_a_camera_anchor_is_the_ray_through_the_located_pixel_at_the_height_read_there():
    camera = dataclasses.asdict(CameraSpec())
    cfg = get_config("tiny", object_height=True, camera_anchor=True, camera=camera)
    model = GoalPredictor(cfg).eval()
    assert model.anchor is None  # no learned head
    b, m = 2, 3
    where = torch.rand(b, m, 2) * 1.6 - 0.8
    out = model(**_inputs(cfg, b), noise=_fixed_noise(cfg, b), blocks_px=where)
    expected = model.camera_ray(where, out["blocks_height"][..., None])
    assert torch.allclose(out["blocks_anchor"], expected, atol=1e-6)
    assert torch.allclose(out["blocks_anchor"][..., 2], out["blocks_height"], atol=1e-6)
    target = out["target"][:, :2]
    assert torch.allclose(out["anchor"], model.camera_ray(target, out["anchor"][:, 2:]), atol=1e-5)  # on its pixel's ray
    assert "camera_ray.origin" not in model.state_dict()  # rebuilt from the config: checkpoints unchanged
    with pytest.raises(ValueError, match="object_height"):
        get_config("tiny", camera_anchor=True, camera=camera)
    with pytest.raises(ValueError, match="camera"):
        GoalPredictor(get_config("tiny", object_height=True, camera_anchor=True))


def test_a_yaw_frame_adds_the_folded_object_yaw_to_the_last_pose_dimension():
    cfg = get_config("tiny", object_yaw=True, arm_yaw_period=0.5)
    model = GoalPredictor(cfg).eval()
    assert not hasattr(GoalPredictor(get_config("tiny", object_yaw=True)), "frame_yaw")  # old configs: no new buffer
    model.frame_yaw[1] = -1.0
    yaw = 0.3  # rad: the head's (cos, sin) of 4 x yaw
    head = torch.tensor([[math.cos(4 * yaw), math.sin(4 * yaw)]] * 2)
    ee = torch.zeros(2, cfg.arm_dim)
    frame = model.frame(torch.tensor([1, 2]), ee, None, head)
    assert frame[0, -1].item() == pytest.approx(-yaw / math.pi, abs=1e-6) and frame[1, -1].item() == 0.0
    assert torch.equal(frame[:, :-1], torch.zeros(2, cfg.arm_dim - 1))
