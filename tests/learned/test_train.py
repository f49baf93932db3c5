"""learned.train: the CLI end to end on a small generated dataset, loss decrease, exact resume, bad input."""
import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

torch = pytest.importorskip("torch")

from learned.model import load_checkpoint  # noqa: E402
from learned.train import parse_overrides, train  # noqa: E402
from tamp.cli import UserError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
HOLDOUT = 0.4  # of the 12 trials of seed 1, 4 (3 successful, 1 failed) are held out at 0.4
TINY = ["--config", "tiny", "--batch-size", "8", "--holdout", str(HOLDOUT), "--no-progress"]
KW = dict(batch_size=8, holdout=HOLDOUT, tensorboard=False)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    from tamp.datagen import generate
    out = tmp_path_factory.mktemp("ds")
    generate(str(ROOT / "problems/stack_obstacle.yaml"), out, 12, seed=1, workers=1, shard_size=4, progress=False)
    return out


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "learned.train", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def _one_line_error(proc, *words):
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    err = proc.stderr.strip()
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("error:")
    for w in words:
        assert w in err, err
    return err


def _log(run):
    with open(Path(run) / "log.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def cli_run(dataset, tmp_path_factory):
    run = tmp_path_factory.mktemp("run") / "r"
    proc = _cli(dataset, "--out", run, *TINY, "--steps", 30, "--eval-every", 10, "--log-every", 5,
                "--checkpoint-every", 10, "--no-tensorboard")
    assert proc.returncode == 0, proc.stderr
    return run, proc


def test_cli_end_to_end_writes_run_files(cli_run, dataset):
    run, proc = cli_run
    assert "step 30" in proc.stdout and "fresh run" in proc.stdout
    for name in ("log.csv", "checkpoint.pt", "model.pt", "config.json"):
        assert (run / name).is_file(), name
    rows = _log(run)
    assert [int(r["step"]) for r in rows] == [5, 10, 15, 20, 25, 30]
    for r in rows:
        assert float(r["train_total"]) > 0 and float(r["samples_per_s"]) > 0
        for p in ("image", "arm", "gripper", "label", "mhp", "value", "prior"):
            assert float(r[f"train_{p}"]) >= 0
    assert all(rows[i]["test_total"] for i in (1, 3, 5)) and not rows[0]["test_total"]  # every 10 steps
    cfg = json.loads((run / "config.json").read_text())
    vocab = json.loads((dataset / "manifest.json").read_text())["label_vocabulary"]
    assert cfg["preset"] == "tiny" and cfg["model"]["num_labels"] == len(vocab)
    assert cfg["dataset"]["vocabulary"] == vocab and len(cfg["dataset"]["fingerprint"]) == 64
    assert cfg["train"]["holdout"] == HOLDOUT and cfg["train"]["batch_size"] == 8
    model, meta = load_checkpoint(run / "model.pt")
    assert meta["vocabulary"] == vocab and meta["step"] == 30 and meta["holdout"] == HOLDOUT
    assert model.cfg.num_labels == len(vocab) and model.cfg.filters == 8
    ck = torch.load(run / "checkpoint.pt", weights_only=True)
    assert ck["step"] == 30 and "optimizer" in ck and "torch" in ck["rng"]
    assert ck["dataset"]["vocabulary"] == vocab
    assert not list(run.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_loss_decreases(cli_run):
    rows = _log(cli_run[0])
    train_loss = [float(r["train_total"]) for r in rows]
    test_loss = [float(r["test_total"]) for r in rows if r["test_total"]]
    assert train_loss[-1] < train_loss[0] - 0.05, train_loss
    assert test_loss[-1] < test_loss[0], test_loss
    assert float(rows[-1]["train_image"]) < float(rows[0]["train_image"])


def test_resume_is_identical_to_an_uninterrupted_run(dataset, tmp_path):
    a = train(dataset, tmp_path / "a", "tiny", 12, checkpoint_every=100, **KW)
    b1 = train(dataset, tmp_path / "b", "tiny", 5, checkpoint_every=100, **KW)
    assert not b1["resumed"] and b1["step"] == 5
    b2 = train(dataset, tmp_path / "b", "tiny", 12, checkpoint_every=100, **KW)
    assert b2["resumed"] and b2["start_step"] == 5 and b2["step"] == 12
    sa = torch.load(tmp_path / "a/model.pt", weights_only=True)["state_dict"]
    sb = torch.load(tmp_path / "b/model.pt", weights_only=True)["state_dict"]
    assert sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)
    assert a["test"]["total"] == pytest.approx(b2["test"]["total"], abs=0.0)
    # the resumed log keeps the rows up to the checkpoint and continues after it
    assert [int(r["step"]) for r in _log(tmp_path / "b")] == [5, 10, 12]
    # asking for a step already reached trains nothing
    b3 = train(dataset, tmp_path / "b", "tiny", 12, **KW)
    assert b3["resumed"] and b3["start_step"] == 12 and b3["step"] == 12
    # different settings are refused, --overwrite (resume=False) starts afresh
    with pytest.raises(UserError, match="other settings"):
        train(dataset, tmp_path / "b", "tiny", 14, **{**KW, "lr": 3e-4})
    c = train(dataset, tmp_path / "b", "tiny", 3, resume=False, **{**KW, "lr": 3e-4})
    assert not c["resumed"] and c["step"] == 3


def test_cli_resume_continues_at_the_saved_step(cli_run, dataset, tmp_path):
    run = tmp_path / "r"
    shutil.copytree(cli_run[0], run)
    proc = _cli(dataset, "--out", run, *TINY, "--steps", 35, "--log-every", 5, "--no-tensorboard")
    assert proc.returncode == 0, proc.stderr
    assert "resumed at step 30" in proc.stdout and "step 35" in proc.stdout
    assert torch.load(run / "checkpoint.pt", weights_only=True)["step"] == 35
    assert [int(r["step"]) for r in _log(run)][-2:] == [30, 35]


def test_bad_dataset_input_is_one_line(cli_run, dataset, tmp_path):
    # missing dataset
    _one_line_error(_cli(tmp_path / "nope", "--out", tmp_path / "r0", *TINY, "--steps", 2), "nope")
    # corrupt shard
    bad = tmp_path / "corrupt"
    shutil.copytree(dataset, bad)
    shard = bad / "shard_00001.h5"
    data = bytearray(shard.read_bytes())
    data[len(data) // 2: len(data) // 2 + 64] = b"\xff" * 64
    shard.write_bytes(bytes(data))
    _one_line_error(_cli(bad, "--out", tmp_path / "r1", *TINY, "--steps", 2), "shard_00001.h5")
    # a dataset whose vocabulary differs from the run's
    other = tmp_path / "other_vocab"
    shutil.copytree(dataset, other)
    m = json.loads((other / "manifest.json").read_text())
    m["label_vocabulary"] = m["label_vocabulary"][:-1] + ["place(on=green):something_else"]
    (other / "manifest.json").write_text(json.dumps(m))
    run = tmp_path / "r2"
    shutil.copytree(cli_run[0], run)
    _one_line_error(_cli(other, "--out", run, *TINY, "--steps", 40), "vocabulary")


def test_bad_settings_and_checkpoint_are_one_line(cli_run, dataset, tmp_path):
    _one_line_error(_cli(dataset, "--out", tmp_path / "r0", *TINY, "--steps", 2, "--set", "bogus=1"), "bogus")
    run = tmp_path / "r1"
    shutil.copytree(cli_run[0], run)
    _one_line_error(_cli(dataset, "--out", run, *TINY, "--steps", 40, "--set", "skips=false"), "other settings")
    (run / "checkpoint.pt").write_bytes(b"not a checkpoint")
    _one_line_error(_cli(dataset, "--out", run, *TINY, "--steps", 40), "checkpoint.pt")


def test_parse_overrides_types():
    ov = parse_overrides(["skips=false", "n_hypotheses=8", "dropout=0.25", "norm=batch"])
    assert ov == {"skips": False, "n_hypotheses": 8, "dropout": 0.25, "norm": "batch"}
    with pytest.raises(UserError):
        parse_overrides(["n_hypotheses=many"])
    with pytest.raises(UserError):
        parse_overrides(["skips"])
