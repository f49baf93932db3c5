"""learned.train: the CLI end to end on a small generated dataset, loss decrease, exact resume, bad input,
TrainConfig's defaults and its mapping from the command line, and the checkpoint module."""
import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

torch = pytest.importorskip("torch")

from learned.data import FrameStream  # noqa: E402
from learned.model import load_checkpoint  # noqa: E402
from learned.train import TrainConfig, build_parser, config_from_args, parse_overrides, train  # noqa: E402
from tamp.cli import UserError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
HOLDOUT = 0.4  # of the 12 trials of seed 1, 4 (3 successful, 1 failed) are held out at 0.4
TINY = ["--config", "tiny", "--batch-size", "8", "--holdout", str(HOLDOUT), "--no-progress"]
KW = dict(batch_size=8, holdout=HOLDOUT, tensorboard=False)


def _tc(steps, **kw):
    return TrainConfig(steps=steps, **{**KW, **kw})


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
    assert meta["domain"] == "stack" and cfg["dataset"]["domain"] == "stack"  # LearnedGoalSampler.load checks it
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
    a = train(dataset, tmp_path / "a", _tc(12, checkpoint_every=100), model_config="tiny")
    b1 = train(dataset, tmp_path / "b", _tc(5, checkpoint_every=100), model_config="tiny")
    assert not b1["resumed"] and b1["step"] == 5
    b2 = train(dataset, tmp_path / "b", _tc(12, checkpoint_every=100), model_config="tiny")
    assert b2["resumed"] and b2["start_step"] == 5 and b2["step"] == 12
    _assert_same_weights(tmp_path / "a/model.pt", tmp_path / "b/model.pt")
    assert a["test"]["total"] == pytest.approx(b2["test"]["total"], abs=0.0)
    # the resumed log keeps the rows up to the checkpoint and continues after it
    assert [int(r["step"]) for r in _log(tmp_path / "b")] == [5, 10, 12]
    # asking for a step already reached trains nothing
    b3 = train(dataset, tmp_path / "b", _tc(12), model_config="tiny")
    assert b3["resumed"] and b3["start_step"] == 12 and b3["step"] == 12
    # different settings are refused, --overwrite (resume=False) starts afresh
    with pytest.raises(UserError, match="other settings"):
        train(dataset, tmp_path / "b", _tc(14, lr=3e-4), model_config="tiny")
    c = train(dataset, tmp_path / "b", _tc(3, lr=3e-4, resume=False), model_config="tiny")
    assert not c["resumed"] and c["step"] == 3


def _assert_same_weights(pa, pb):
    sa = torch.load(pa, weights_only=True)["state_dict"]
    sb = torch.load(pb, weights_only=True)["state_dict"]
    assert sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


def test_an_interrupted_run_resumes_from_its_last_periodic_checkpoint(dataset, tmp_path, monkeypatch):
    import learned.train_loop as lt  # the loop evaluates through its own module's heldout_loss
    ref = train(dataset, tmp_path / "ref", _tc(12, log_every=2, eval_every=6), model_config="tiny")
    calls = []

    def interrupted(*args, **kwargs):  # the first evaluation (step 6) is where the run "dies"
        calls.append(1)
        raise RuntimeError("interrupted")

    with monkeypatch.context() as m:
        m.setattr(lt, "heldout_loss", interrupted)
        with pytest.raises(RuntimeError, match="interrupted"):
            train(dataset, tmp_path / "r", _tc(12, log_every=2, eval_every=6, checkpoint_every=4), model_config="tiny")
    assert calls and torch.load(tmp_path / "r/checkpoint.pt", weights_only=True)["step"] == 4
    res = train(dataset, tmp_path / "r", _tc(12, log_every=2, eval_every=6, checkpoint_every=4), model_config="tiny")
    assert res["resumed"] and res["start_step"] == 4 and res["step"] == 12
    _assert_same_weights(tmp_path / "ref/model.pt", tmp_path / "r/model.pt")
    assert res["test"]["total"] == pytest.approx(ref["test"]["total"], abs=0.0)
    assert [int(r["step"]) for r in _log(tmp_path / "r")] == [2, 4, 6, 8, 10, 12]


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


# ---- TrainConfig and the command line ------------------------------------------------------------------

def _args(*flags):
    return build_parser().parse_args(["DATA", "--out", "RUN", *flags])


def test_train_config_has_one_step_default_shared_with_the_cli():
    import learned.train as lt
    from learned.train_config import DEFAULT_STEPS
    assert DEFAULT_STEPS == 20000 and TrainConfig().steps == DEFAULT_STEPS
    assert build_parser().get_default("steps") == DEFAULT_STEPS and f"--steps {DEFAULT_STEPS}" in lt.__doc__
    # no flag: TrainConfig's defaults (the CLI shows a progress bar unless --no-progress)
    assert config_from_args(_args()) == TrainConfig(progress=True)
    assert config_from_args(_args("--no-progress")) == TrainConfig()


def test_cli_flags_map_to_train_config_fields():
    # the navigation model card's command
    args = _args("--config", "fast", "--steps", "1200", "--set", "n_hypotheses=4", "--eval-every", "300",
                 "--checkpoint-every", "300", "--threads", "2", "--no-progress")
    assert args.config == "fast" and args.overrides == ["n_hypotheses=4"]
    assert config_from_args(args) == TrainConfig(steps=1200, eval_every=300, checkpoint_every=300, threads=2)
    # a warm start and every other flag
    args = _args("--init", "runs/default/model.pt", "--lr", "5e-4", "--batch-size", "16", "--seed", "3",
                 "--holdout", "0.2", "--eval-batches", "2", "--log-every", "5", "--buffer-shards", "4",
                 "--grad-clip", "1.5", "--device", "cpu", "--overwrite", "--no-tensorboard")
    assert config_from_args(args) == TrainConfig(
        init="runs/default/model.pt", lr=5e-4, batch_size=16, seed=3, holdout=0.2, eval_batches=2, log_every=5,
        buffer_shards=4, grad_clip=1.5, device="cpu", resume=False, tensorboard=False, progress=True)
    assert config_from_args(_args("--resume")).resume is True and config_from_args(_args()).resume is None


def test_train_config_settings_validation_and_api():
    tc = TrainConfig()
    # the "train" section of config.json / checkpoint.pt keeps its keys
    assert list(tc.settings()) == ["batch_size", "lr", "seed", "holdout", "buffer_shards", "steps", "eval_every",
                                   "eval_batches", "checkpoint_every", "log_every", "grad_clip", "optimizer"]
    assert tc.settings()["optimizer"] == "adam" and tc.settings()["steps"] == 20000
    assert TrainConfig(eval_every=0, checkpoint_every=-1, log_every=0).settings()["eval_every"] == 1
    assert tc.replace(steps=5).steps == 5 and tc.steps == 20000
    import dataclasses
    with pytest.raises(dataclasses.FrozenInstanceError):
        tc.steps = 3
    for bad in (dict(steps=-1), dict(batch_size=0), dict(lr=0.0), dict(holdout=1.0), dict(optimizer="sgd")):
        with pytest.raises(UserError):
            TrainConfig(**bad)
    with pytest.raises(TypeError, match="TrainConfig"):
        train("nowhere", "nowhere", "tiny")


def test_checkpoint_files_are_atomic_and_checked(tmp_path, monkeypatch):
    import errno

    from learned.checkpoint import load_run_checkpoint, save_torch_atomic
    from tamp import fileio
    path = tmp_path / "x.pt"
    save_torch_atomic({"format": "other"}, path)
    assert torch.load(path, weights_only=True) == {"format": "other"}

    def failing(fd):
        raise OSError(errno.EFBIG, "File too large")

    monkeypatch.setattr(fileio.os, "fsync", failing)
    with pytest.raises(fileio.WriteError, match=f"^{path}: cannot write the file \\(File too large"):
        save_torch_atomic({"format": "new"}, path)
    monkeypatch.undo()
    assert torch.load(path, weights_only=True) == {"format": "other"}  # the old file is intact
    assert not list(tmp_path.glob(".*.tmp"))
    with pytest.raises(UserError, match="not a training checkpoint"):
        load_run_checkpoint(path)
    with pytest.raises(UserError, match="unreadable checkpoint"):
        load_run_checkpoint(tmp_path / "missing.pt")


def test_a_log_row_that_cannot_be_written_is_a_one_line_error_naming_log_csv(tmp_path):
    import errno

    from learned.train_log import RunLog
    from tamp.fileio import WriteError

    log = RunLog(tmp_path, 0, tensorboard=False)

    class Full:
        def write(self, text):
            raise OSError(errno.EFBIG, "File too large")

        def flush(self):
            pass

    log._w = csv.DictWriter(Full(), fieldnames=["step"], extrasaction="ignore")
    with pytest.raises(WriteError) as info:
        log.write({"step": 1})
    assert str(info.value) == (f"{tmp_path / 'log.csv'}: cannot write the file (File too large; over the process's "
                               "file-size limit, ulimit -f)")
    log.close()


def test_a_shuffled_stream_keeps_partial_batches_when_asked_so_the_frame_fit_sees_small_shards(dataset):
    """Shards of 4 trials hold fewer frames than a 512-frame batch: dropping partial batches used to leave
    the frame fit with no frame at all (the navigation weights were once trained so)."""
    def count(**kw):
        return sum(len(b["action"]) for b in FrameStream(dataset, split="all", batch_size=512, shuffle=True,
                                                         epochs=1, **kw))

    total = sum(len(b["action"]) for b in FrameStream(dataset, split="all", batch_size=512, shuffle=False, epochs=1))
    assert total > 0 and count() == 0 and count(drop_last=False) == total


def test_the_frame_fit_reads_every_training_frame_and_says_when_no_label_has_enough(dataset, tmp_path, capsys):
    train(dataset, tmp_path / "r", _tc(2), model_config="tiny")
    frames = json.loads((tmp_path / "r" / "config.json").read_text())["frames"]
    n_train = sum(len(b["action"]) for b in FrameStream(dataset, split="train", holdout=HOLDOUT, batch_size=512,
                                                         shuffle=False, epochs=1))
    assert frames["frames"] == n_train > 0
    assert frames["labels_fitted"] == 0  # 12 trials: no label has 20 frames
    assert "frame_fit found no label with 20 or more training frames" in capsys.readouterr().err


def test_a_recipe_sets_the_shipped_command_and_flags_given_win():
    import pytest

    from learned.recipes import recipe_names
    from learned.train import parse_args
    from tamp.cli import UserError

    assert "stack_prompted" in recipe_names()
    args = parse_args(["data/a", "data/b", "--out", "runs/x", "--recipe", "stack_prompted"])
    assert (args.config, args.steps, args.seed) == ("fast", 5000, 0)
    assert "object_height=true" in args.overrides and "w_height=5" in args.overrides
    mine = parse_args(["data/a", "--out", "runs/x", "--recipe", "stack_prompted", "--steps", "7", "--set", "w_height=1"])
    assert mine.steps == 7 and mine.overrides[-1] == "w_height=1"  # given flags win over the recipe's
    with pytest.raises(UserError, match="no recipe 'nope'"):
        parse_args(["data/a", "--out", "runs/x", "--recipe", "nope"])
