"""The MHP loss against a hand computation, and where its gradients go."""
import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from learned.config import get_config  # noqa: E402
from learned.loss import mhp_loss  # noqa: E402

B, N, L, HW = 2, 3, 4, 8


def _cfg(**kw):
    return get_config("tiny", num_labels=L, n_hypotheses=N, **kw)


def _batch(seed=0, success=(1.0, 0.0)):
    g = torch.Generator().manual_seed(seed)
    out = {
        "image": torch.rand(B, N, 3, HW, HW, generator=g),
        "arm": torch.randn(B, N, 6, generator=g),
        "gripper": torch.rand(B, N, 1, generator=g),
        "label_logits": torch.randn(B, N, L, generator=g),
        "value": torch.rand(B, generator=g) * 0.8 + 0.1,
        "prior_logits": torch.randn(B, L, generator=g),
    }
    target = {
        "image": torch.rand(B, 3, HW, HW, generator=g),
        "arm": torch.randn(B, 6, generator=g),
        "gripper": torch.rand(B, 1, generator=g),
        "label": torch.tensor([1, 3]),
        "success": torch.tensor(success),
        "action_label": torch.tensor([2, 0]),
    }
    for v in out.values():
        v.requires_grad_(True)
    return out, target


def _log_softmax(x):
    x = np.asarray(x, dtype=np.float64)
    return x - x.max() - math.log(np.exp(x - x.max()).sum())


def _hand(out, target, cfg):
    o = {k: v.detach().double().numpy() for k, v in out.items()}
    t = {k: v.detach().numpy() for k, v in target.items()}
    per_sample, winners, win_terms = [], [], []
    for b in range(B):
        costs, terms = [], []
        for i in range(N):
            img = np.abs(o["image"][b, i] - t["image"][b]).mean()
            arm = np.abs(o["arm"][b, i] - t["arm"][b]).mean()
            grip = np.abs(o["gripper"][b, i] - t["gripper"][b]).mean()
            lab = -_log_softmax(o["label_logits"][b, i])[t["label"][b]]
            terms.append((img, arm, grip, lab))
            costs.append(cfg.w_image * img + cfg.w_arm * arm + cfg.w_gripper * grip + cfg.w_label * lab)
        w = int(np.argmin(costs))
        winners.append(w)
        win_terms.append(terms[w])
        per_sample.append(cfg.w_min * min(costs) + cfg.w_mean * sum(costs) / N)
    mhp = sum(per_sample) / B
    value = 0.0
    for b in range(B):
        v, y = o["value"][b], t["success"][b]
        value -= (y * math.log(v) + (1 - y) * math.log(1 - v)) / B
    n_succ = sum(1 for b in range(B) if t["success"][b] > 0.5)
    prior = sum(-_log_softmax(o["prior_logits"][b])[t["action_label"][b]]
                for b in range(B) if t["success"][b] > 0.5) / max(n_succ, 1)
    total = mhp + cfg.w_value * value + cfg.w_prior * prior
    return total, dict(mhp=mhp, value=value, prior=prior, winner=winners,
                       image=np.mean([w[0] for w in win_terms]), arm=np.mean([w[1] for w in win_terms]),
                       gripper=np.mean([w[2] for w in win_terms]), label=np.mean([w[3] for w in win_terms]))


def test_matches_hand_computation():
    torch.manual_seed(0)
    cfg = _cfg()
    out, target = _batch()
    total, parts = mhp_loss(out, target, cfg)
    exp_total, exp = _hand(out, target, cfg)
    assert total.item() == pytest.approx(exp_total, rel=1e-5)
    for k in ("mhp", "value", "prior", "image", "arm", "gripper", "label"):
        assert parts[k].item() == pytest.approx(exp[k], rel=1e-5, abs=1e-7), k
    assert parts["winner"].tolist() == exp["winner"]
    assert parts["costs"].shape == (B, N)


def test_value_logits_path_matches_probabilities():
    torch.manual_seed(0)
    cfg = _cfg()
    out, target = _batch()
    logits = torch.logit(out["value"].detach())
    out2 = dict(out, value_logits=logits)
    t1, p1 = mhp_loss(out, target, cfg)
    t2, p2 = mhp_loss(out2, target, cfg)
    assert p2["value"].item() == pytest.approx(p1["value"].item(), rel=1e-5)
    assert t2.item() == pytest.approx(t1.item(), rel=1e-5)


def test_gradient_goes_to_winner_plus_mean_term():
    torch.manual_seed(0)
    cfg = _cfg()
    out, target = _batch()
    total, parts = mhp_loss(out, target, cfg)
    total.backward()
    winner = parts["winner"].tolist()
    w_win, w_other = cfg.w_min + cfg.w_mean / N, cfg.w_mean / N
    for b in range(B):
        for i in range(N):
            w = w_win if i == winner[b] else w_other
            # d/dx of w * w_v * mean|x - y| / B  ==  w * w_v * sign(x - y) / (numel * B)
            sign_arm = torch.sign(out["arm"][b, i] - target["arm"][b]).detach()
            assert torch.allclose(out["arm"].grad[b, i], w * cfg.w_arm * sign_arm / (6 * B), atol=1e-7)
            sign_img = torch.sign(out["image"][b, i] - target["image"][b]).detach()
            assert torch.allclose(out["image"].grad[b, i], w * cfg.w_image * sign_img / (3 * HW * HW * B),
                                  atol=1e-9)
            sign_g = torch.sign(out["gripper"][b, i] - target["gripper"][b]).detach()
            assert torch.allclose(out["gripper"].grad[b, i], w * cfg.w_gripper * sign_g / B, atol=1e-7)
            p = torch.softmax(out["label_logits"][b, i].detach(), -1)
            onehot = torch.nn.functional.one_hot(target["label"][b], L).float()
            assert torch.allclose(out["label_logits"].grad[b, i], w * cfg.w_label * (p - onehot) / B, atol=1e-7)


def test_pure_min_loss_touches_only_the_winner():
    torch.manual_seed(0)
    cfg = _cfg(w_min=1.0, w_mean=0.0)
    out, target = _batch()
    total, parts = mhp_loss(out, target, cfg)
    total.backward()
    for b, w in enumerate(parts["winner"].tolist()):
        for i in range(N):
            nonzero = out["arm"].grad[b, i].abs().sum().item() > 0
            assert nonzero == (i == w)


def test_prior_ignores_failed_samples():
    torch.manual_seed(0)
    cfg = _cfg()
    out, target = _batch(success=(1.0, 0.0))
    total, parts = mhp_loss(out, target, cfg)
    total.backward()
    assert out["prior_logits"].grad[1].abs().sum().item() == 0.0
    assert out["prior_logits"].grad[0].abs().sum().item() > 0.0
    # the value loss does use the failed sample
    assert out["value"].grad[1].abs().item() > 0.0


def test_prior_is_zero_when_no_success():
    torch.manual_seed(0)
    cfg = _cfg()
    out, target = _batch(success=(0.0, 0.0))
    total, parts = mhp_loss(out, target, cfg)
    total.backward()
    assert parts["prior"].item() == 0.0
    assert parts["n_success"].item() == 0.0
    assert out["prior_logits"].grad.abs().sum().item() == 0.0
    assert torch.isfinite(total)


def test_optional_latent_term():
    torch.manual_seed(0)
    h_dim = 5
    out, target = _batch()
    out["h_next"] = torch.randn(B, N, h_dim, requires_grad=True)
    target["h_goal"] = torch.randn(B, h_dim)
    base, _ = mhp_loss(out, target, _cfg())                 # w_latent = 0: ignored
    cfg = _cfg(w_latent=0.5)
    total, parts = mhp_loss(out, target, cfg)
    assert "latent" in parts and "latent" not in mhp_loss(out, target, _cfg())[1]
    lat = (out["h_next"] - target["h_goal"][:, None]).abs().mean(-1).detach()  # (B,N)
    _, p0 = mhp_loss(out, target, _cfg())
    costs = p0["costs"] + 0.5 * lat
    exp = (cfg.w_min * costs.min(1).values + cfg.w_mean * costs.mean(1)).mean()
    assert parts["mhp"].item() == pytest.approx(exp.item(), rel=1e-5)
    assert total.item() > base.item()


def test_a_periodic_arm_yaw_is_compared_modulo_its_period():
    from learned.loss import arm_error

    pred = torch.tensor([[0.1, 0.2, 0.3, 0.0, 0.0, 0.24]])
    target = torch.tensor([[0.1, 0.2, 0.3, 0.0, 0.0, -0.24]])   # both edges of the fold: 0.02 apart, not 0.48
    assert arm_error(pred, target)[0, -1] == pytest.approx(0.48)
    assert arm_error(pred, target, 0.5)[0, -1] == pytest.approx(0.02, abs=1e-6)
    assert torch.equal(arm_error(pred, target, 0.5)[0, :-1], arm_error(pred, target)[0, :-1])


def test_the_all_blocks_yaw_term_reads_only_the_valid_blocks():
    cfg = _cfg(object_yaw=True, w_block_yaw=2.0)
    out, target = _batch()
    quarter = math.pi / 8  # a quarter turn's symmetry: 4 x yaw = pi / 2, (cos, sin) = (0, 1)
    out["blocks_yaw"] = torch.tensor([[[0.0, 1.0], [5.0, 5.0]], [[1.0, 0.0], [0.0, 1.0]]])
    target.update(blocks_yaw=torch.tensor([[quarter, 0.0], [0.0, 0.0]]),
                  blocks_valid=torch.tensor([[1.0, 0.0], [1.0, 1.0]]))
    _, parts = mhp_loss(out, target, cfg)
    # exact on three valid blocks but the last, which is off by (1, 1): mean |.| over (cos, sin) = 1
    assert parts["block_yaw"].item() == pytest.approx(1.0 / 3.0, abs=1e-6)
    total_off, _ = mhp_loss(out, target, _cfg(object_yaw=True, w_block_yaw=0.0))
    total_on, _ = mhp_loss(out, target, cfg)
    assert (total_on - total_off).item() == pytest.approx(2.0 / 3.0, abs=1e-5)


def test_the_height_terms_compare_every_valid_block_with_its_centre():
    cfg = _cfg(object_height=True, w_height=3.0)
    out, target = _batch()
    out["blocks_height"] = torch.tensor([[0.025, 9.0], [0.075, 0.125]])
    out["blocks_anchor"] = torch.tensor([[[0.1, 0.2, 0.025], [9.0, 9.0, 9.0]], [[0.0, 0.0, 0.075], [0.3, 0.0, 0.125]]])
    target.update(blocks_xyz=torch.tensor([[[0.1, 0.2, 0.025], [0.0, 0.0, 0.0]], [[0.0, 0.0, 0.025], [0.0, 0.0, 0.125]]]),
                  blocks_valid=torch.tensor([[1.0, 0.0], [1.0, 1.0]]))
    _, parts = mhp_loss(out, target, cfg)
    assert parts["block_height"].item() == pytest.approx(1.0 / 3, abs=1e-5)  # one valid block a unit (5 cm) high, squared
    assert parts["block_anchor"].item() == pytest.approx((0.05 + 0.3) / 3 / 3, abs=1e-6)
    total_off, _ = mhp_loss(out, target, _cfg(object_height=True, w_height=0.0))
    total_on, _ = mhp_loss(out, target, cfg)
    assert (total_on - total_off).item() == pytest.approx(3.0 * (1.0 / 3 + 0.35 / 9), abs=1e-5)


def test_the_foot_term_supervises_the_second_heatmap_where_the_object_is_known():
    from learned.loss import locate_loss

    s = 8
    out, target = _batch()
    logp = torch.log_softmax(torch.randn(B, s * s, generator=torch.Generator().manual_seed(3)), dim=-1)
    out["foot_logp"] = logp
    target.update(ref_foot_px=torch.tensor([[0.0, 0.5], [-0.5, 0.0]]), ref_valid=torch.tensor([1.0, 0.0]))
    total_on, parts = mhp_loss(out, target, _cfg(w_foot=2.0))
    total_off, _ = mhp_loss(out, target, _cfg(w_foot=0.0))
    expected = locate_loss(logp[:1], target["ref_foot_px"][:1], torch.ones(1))
    assert parts["foot"].item() == pytest.approx(expected.item(), rel=1e-6)
    assert (total_on - total_off).item() == pytest.approx(2.0 * expected.item(), rel=1e-5)
