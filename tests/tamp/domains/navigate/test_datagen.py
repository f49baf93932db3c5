"""Datagen through the shared command in the navigation domain: a tiny dataset with both outcomes."""
import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

from tamp.datagen.run import generate, trial_seed
from tamp.domains.navigate.expert import NavExpert, NavExpertConfig, noisy_path
from tamp.problem import load_problem

ROOT = Path(__file__).resolve().parents[4]
FILE = str(ROOT / "problems" / "navigate.yaml")


def test_the_datagen_command_writes_a_navigation_dataset(tmp_path):
    out = tmp_path / "nav"
    r = subprocess.run([sys.executable, "-m", "tamp.datagen", FILE, "--trials", "6", "--out", str(out), "--seed", "0",
                        "--workers", "1", "--shard-size", "3"], cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stdout + r.stderr
    m = json.loads((out / "manifest.json").read_text())
    assert m["domain"] == "navigate" and m["counts"]["trials"] == 6 and len(m["shards"]) == 2
    assert m["label_vocabulary"] == ["none"] + [f"investigate({o}):drive" for o in ("barrel", "barricade", "pylon", "block")]
    with h5py.File(out / m["shards"][0]["file"]) as f:
        assert f["obs/image"].shape[1:] == (64, 64, 3)
        assert f["state/block_poses"].shape[1:] == (4, 4, 4)  # the four objects' poses, vocabulary order
        q, ee = f["state/q"][:], f["obs/ee_pose"][:]
        assert q.shape[1] == f["obs/q"].shape[1] == 3 and ee.shape[1] == 6  # q: (x, y, yaw); ee_pose: its six numbers
        assert np.allclose(ee[:, [0, 1, 5]], q, atol=1e-5) and np.allclose(ee[:, 2:5], 0.0)  # (x, y, 0, 0, 0, yaw)
        assert set(f["frames/label"][:]) <= {1, 2, 3, 4}


def test_trials_are_seeded_and_both_outcomes_occur():
    expert = NavExpert(lambda s: load_problem(FILE, seed=s), NavExpertConfig())
    trials = [expert.run(trial_seed(0, n)) for n in range(12)]
    again = expert.run(trial_seed(0, 3))
    assert again.success == trials[3].success and np.allclose(again.observations[-1][1].q, trials[3].observations[-1][1].q)
    assert any(t.success for t in trials) and not all(t.success for t in trials)
    for t in trials:
        assert len(t.frames) >= 1 and (t.success or t.failure in ("contact", "missed", "planning", "time_out"))


def test_the_noisy_path_keeps_the_start_and_moves_the_end_by_the_noise():
    w = np.zeros((41, 3))
    w[:, 0] = np.linspace(0, 2, 41)
    cfg = NavExpertConfig(xy_noise=0.15, yaw_noise=0.15)
    out = noisy_path(w, np.random.default_rng(0), cfg)
    assert np.allclose(out[0], w[0]) and np.allclose(out[:15], w[:15])  # untouched until the last metre
    off = out[-1] - w[-1]
    assert 0 < np.abs(off[:2]).max() <= 0.15 and 0 < abs(off[2]) <= 0.15
