"""learned.evaluate / learned.metrics / learned.ablate: the CLI end to end, AUC, orientation symmetry, ablation."""
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from learned.eval_metrics import HEAD_METRICS, METRICS, RAISED_METRICS  # noqa: E402
from learned.eval_report import plot_reliability  # noqa: E402
from learned.evaluate import evaluate  # noqa: E402
from learned.metrics import expected_calibration_error, rankdata, reliability_bins, roc_auc  # noqa: E402
from tamp.domains.stack.encoding import decode_pose, encode_pose, orientation_error_deg  # noqa: E402
from learned.train import TrainConfig, train  # noqa: E402
from tamp.cli import UserError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
HOLDOUT = 0.4  # 4 of the 12 trials of seed 1 (successful and failed ones) are held out


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    from tamp.datagen import generate
    out = tmp_path_factory.mktemp("ds")
    generate(str(ROOT / "problems/stack_obstacle.yaml"), out, 12, seed=1, workers=1, shard_size=4, progress=False)
    return out


@pytest.fixture(scope="module")
def run(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "r"
    train(dataset, out, TrainConfig(steps=30, batch_size=8, holdout=HOLDOUT, eval_every=10, tensorboard=False),
          model_config="tiny")
    return out


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "learned.evaluate", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


# ---- the CLI ------------------------------------------------------------------------------------------

def test_cli_end_to_end(run, dataset, tmp_path):
    proc = _cli(run, dataset, "--out", tmp_path / "ev", "--examples", 4)
    assert proc.returncode == 0, proc.stderr
    for name in ("eval.md", "eval.json", "imagined.png", "reliability.png"):
        assert (tmp_path / "ev" / name).is_file(), name
    res = json.loads((tmp_path / "ev/eval.json").read_text())
    m = res["metrics"]
    assert res["holdout"] == HOLDOUT and res["step"] == 30
    assert m["n_trials"] == 4 and m["n_samples"] > 0 and 0 < m["n_success_samples"] < m["n_samples"]
    for key, (_, _, (lo, hi)) in METRICS.items():
        if key in HEAD_METRICS:  # the object-yaw head's: this model has none
            assert key not in m, key
            continue
        if key in RAISED_METRICS and m.get("raised_frames") is None:  # no held-out object stands on another
            assert key not in m, key
            continue
        v = m[key]
        assert v is not None and math.isfinite(v) and lo <= v <= hi, (key, v)
    assert m["image_mae_best"] <= m["image_mae_mean"] + 1e-9
    assert m["pos_err_cm_median"] <= m["winner_pos_err_cm_median"] + 1e-9
    assert len(m["winner_share"]) == 4 and sum(m["winner_share"]) == pytest.approx(1.0, abs=1e-3)
    md = (tmp_path / "ev/eval.md").read_text()
    assert "| metric | value |" in md and "coverage_2cm" in md and "value_auc" in md and "value_ece" in md
    bins = m["value_reliability"]
    assert len(bins) == 10 and sum(b["count"] for b in bins) == m["n_samples"]
    import matplotlib.image
    img = matplotlib.image.imread(tmp_path / "ev/imagined.png")
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400  # 4 rows x (2 + 4) columns


def test_evaluate_function_and_batches_limit(run, dataset):
    full = evaluate(run, dataset, write=False)
    one = evaluate(run, dataset, write=False, batches=1, batch_size=8)
    assert one["metrics"]["n_samples"] == 8 < full["metrics"]["n_samples"]
    again = evaluate(run, dataset, write=False)
    assert again["metrics"] == full["metrics"]  # fixed noise generator: deterministic


def test_bad_input_is_one_line(run, dataset, tmp_path):
    # no model in the run directory
    proc = _cli(tmp_path, dataset)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "model.pt" in proc.stderr
    # corrupt model file
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "model.pt").write_bytes((run / "model.pt").read_bytes()[:500])
    proc = _cli(bad, dataset)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "corrupt" in proc.stderr
    # another vocabulary
    other = tmp_path / "other"
    shutil.copytree(dataset, other)
    m = json.loads((other / "manifest.json").read_text())
    m["label_vocabulary"] = list(reversed(m["label_vocabulary"]))
    (other / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(UserError, match="vocabulary"):
        evaluate(run, other, write=False)
    with pytest.raises(UserError, match="no such dataset"):
        evaluate(run, tmp_path / "missing", write=False)


# ---- metrics --------------------------------------------------------------------------------------------

def _auc_pairwise(scores, labels):
    pos = [s for s, l in zip(scores, labels) if l]
    neg = [s for s, l in zip(scores, labels) if not l]
    wins = sum(1.0 if p > n else 0.5 if p == n else 0.0 for p in pos for n in neg)
    return wins / (len(pos) * len(neg))


def test_auc_equals_brute_force_pairwise():
    rng = np.random.default_rng(0)
    for trial in range(20):
        n = int(rng.integers(2, 40))
        labels = rng.random(n) < 0.4
        if labels.all() or not labels.any():
            labels[0] = not labels[0]
        scores = np.round(rng.random(n), 1)  # rounding makes ties
        assert roc_auc(scores, labels) == pytest.approx(_auc_pairwise(scores, labels), abs=1e-12)
    assert roc_auc([0.1, 0.2, 0.8, 0.9], [0, 0, 1, 1]) == 1.0
    assert roc_auc([0.9, 0.8, 0.2, 0.1], [0, 0, 1, 1]) == 0.0
    assert roc_auc([0.5, 0.5, 0.5], [0, 1, 1]) == 0.5
    assert math.isnan(roc_auc([0.1, 0.2], [1, 1]))
    assert rankdata([3.0, 1.0, 3.0, 2.0]).tolist() == [3.5, 1.0, 3.5, 2.0]


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _tool(yaw, tilt=0.0, xyz=(-0.5, 0.1, 0.1)):
    X = np.eye(4)
    X[:3, :3] = _rz(yaw) @ _rx(tilt) @ np.diag([1.0, -1.0, -1.0])  # tool pointing down, turned, tilted
    X[:3, 3] = xyz
    return X


@pytest.mark.parametrize("yaw", [0.0, 0.3, -1.2, -math.pi / 2, 2.5])
@pytest.mark.parametrize("tilt", [0.0, 0.2])
def test_orientation_error_symmetry(yaw, tilt):
    true = encode_pose(_tool(yaw, tilt))
    assert orientation_error_deg(true, true) == pytest.approx(0.0, abs=1e-4)
    # a half-turn about the tool's own approach axis is the same grasp
    flipped_tool = _tool(yaw, tilt)
    flipped_tool[:3, :3] = flipped_tool[:3, :3] @ _rz(math.pi)
    assert orientation_error_deg(encode_pose(flipped_tool), true) == pytest.approx(0.0, abs=1e-4)
    # yaw + pi in the encoding (the fold) is zero error too
    v = true.copy()
    v[5] += 1.0
    assert orientation_error_deg(v, true) == pytest.approx(0.0, abs=1e-4)
    assert not np.allclose(decode_pose(v)[:3, :3], decode_pose(true)[:3, :3], atol=1e-3)
    # a quarter turn is the cube's other grasp (0), a 30 degree turn 30, a 10 degree tilt 10
    assert orientation_error_deg(encode_pose(_tool(yaw + math.pi / 2, tilt)), true) == pytest.approx(0.0, abs=1e-3)
    assert orientation_error_deg(encode_pose(_tool(yaw + math.radians(30), tilt)), true) == pytest.approx(30.0, abs=1e-3)
    assert orientation_error_deg(encode_pose(_tool(yaw, tilt + math.radians(10))), true) == pytest.approx(10.0, abs=1e-3)


# ---- ablation ------------------------------------------------------------------------------------------

def test_ablate_runs_with_tiny_steps(dataset, tmp_path):
    from learned.ablate import main
    main([str(dataset), "--out", str(tmp_path / "abl"), "--steps", "2", "--config", "tiny", "--batch-size", "8",
          "--holdout", str(HOLDOUT), "--batches", "2", "--no-progress", "--eval-every", "2"])
    md = (tmp_path / "abl/ablation.md").read_text()
    res = json.loads((tmp_path / "abl/ablation.json").read_text())
    assert set(res["runs"]) == {"baseline", "no_skips", "no_noise", "dropout_0.5", "nh_1"}
    for name in res["runs"]:
        assert name in md and (tmp_path / "abl/runs" / name / "model.pt").is_file()
        assert res["runs"][name]["metrics"]["n_samples"] == res["runs"]["baseline"]["metrics"]["n_samples"] > 0
    assert [e["variant"] for e in res["effects"]] == ["no_skips", "no_noise", "dropout_0.5", "nh_1"]
    assert "4.1x" in md and "1.7x" in md  # the papers' skip effects next to ours
    cfg = {n: json.loads((tmp_path / "abl/runs" / n / "config.json").read_text())["model"] for n in res["runs"]}
    assert cfg["baseline"]["skips"] and not cfg["no_skips"]["skips"]
    assert (cfg["baseline"]["noise_dim"], cfg["no_noise"]["noise_dim"]) == (32, 0)
    assert (cfg["baseline"]["dropout"], cfg["dropout_0.5"]["dropout"]) == (0.125, 0.5)
    assert (cfg["baseline"]["n_hypotheses"], cfg["nh_1"]["n_hypotheses"]) == (4, 1)


# ---- value calibration ------------------------------------------------------------------------------

def test_ece_of_a_small_hand_worked_case():
    # bin [0.1, 0.2): predicted 0.1, observed 1/2 -> gap 0.4; bin [0.9, 1]: predicted 0.9, observed 1 -> 0.1
    probs, labels = np.array([0.1, 0.1, 0.9, 0.9]), np.array([0, 1, 1, 1])
    assert expected_calibration_error(probs, labels) == pytest.approx(0.5 * 0.4 + 0.5 * 0.1)
    bins = reliability_bins(probs, labels)
    assert [b["count"] for b in bins] == [0, 2, 0, 0, 0, 0, 0, 0, 0, 2]
    assert bins[1]["frequency"] == 0.5 and bins[9]["mean_prob"] == pytest.approx(0.9) and bins[0]["frequency"] is None
    assert reliability_bins([1.0], [1])[9]["count"] == 1  # a probability of 1 falls in the last bin
    assert math.isnan(expected_calibration_error([], []))


def test_ece_is_small_for_calibrated_and_large_for_overconfident_predictions():
    rng = np.random.default_rng(0)
    p = rng.uniform(size=20000)
    y = rng.uniform(size=p.size) < p  # outcomes drawn with the predicted probabilities
    assert expected_calibration_error(p, y) < 0.02
    sharp = np.where(p > 0.5, 0.99, 0.01)  # the same outcomes, predicted near-certainly
    assert expected_calibration_error(sharp, y) > 0.2
    assert roc_auc(p, y) == pytest.approx(roc_auc(sharp, y), abs=0.1)  # ranking alone does not see it


def test_reliability_plot_is_written_headless(tmp_path):
    rng = np.random.default_rng(1)
    p = rng.uniform(size=500)
    y = rng.uniform(size=p.size) < p
    path = tmp_path / "reliability.png"
    plot_reliability(reliability_bins(p, y), path, expected_calibration_error(p, y), roc_auc(p, y))
    import matplotlib.image
    img = matplotlib.image.imread(path)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 300 and img[..., :3].std() > 0.05
    assert not list(tmp_path.glob(".*.tmp.png"))
