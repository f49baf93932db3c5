"""Demonstrations: determinism across workers, resume, corrupt shards, failure kinds, re-rendered goals."""
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from tamp.datagen import DatasetError, generate, open_dataset, trial_seed
from tamp.domains.stack.expert import Expert, ExpertConfig
from tamp.problem import load_problem
from tamp.state import WorldState
from tamp.domains.stack.world import World

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = str(ROOT / "problems" / "stack_obstacle.yaml")


def shard_arrays(root: Path) -> dict:
    out = {}
    for path in sorted(root.glob("shard_*.h5")):
        with h5py.File(path, "r") as f:
            f.visititems(lambda name, obj: out.__setitem__(f"{path.name}/{name}", obj[()])
                         if isinstance(obj, h5py.Dataset) else None)
    return out


def same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "one_worker"
    generate(PROBLEM, out, 8, seed=5, workers=1, shard_size=3, progress=False)
    return out


def test_dataset_is_the_same_whatever_the_number_of_workers(small, tmp_path):
    generate(PROBLEM, tmp_path / "two", 8, seed=5, workers=2, shard_size=3, progress=False)
    assert same(shard_arrays(small), shard_arrays(tmp_path / "two"))
    m = open_dataset(small).manifest
    assert m["counts"]["trials"] == 8 and len(m["shards"]) == 3
    assert m["label_vocabulary"][0] == "none" and len(m["label_vocabulary"]) == 37


def test_resume_after_a_killed_run_gives_the_same_dataset(small, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "tamp.datagen", PROBLEM, "--trials", "8", "--out", str(out), "--seed", "5",
           "--workers", "1", "--shard-size", "3"]
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not list(out.glob("shard_*.h5")) and time.time() < deadline and p.poll() is None:
        time.sleep(0.05)
    p.kill()
    p.wait()
    assert len(list(out.glob("shard_*.h5"))) < 3, "the run finished before it could be killed"
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert not list(out.glob(".*.tmp"))
    assert same(shard_arrays(small), shard_arrays(out))


def test_corrupt_or_truncated_shard_is_rejected_by_name(small, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(small, copy)
    victim = sorted(copy.glob("shard_*.h5"))[1]
    data = bytearray(victim.read_bytes())
    victim.write_bytes(bytes(data[: len(data) // 2]))
    with pytest.raises(DatasetError, match=victim.name):
        open_dataset(copy)
    r = subprocess.run([sys.executable, "-m", "tamp.datagen", "--stats", str(copy)], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and victim.name in r.stderr and "Traceback" not in r.stderr


def test_a_different_dataset_in_the_output_directory_is_refused(small):
    from tamp.cli import UserError

    with pytest.raises(UserError, match="another problem"):
        generate(PROBLEM, small, 8, seed=6, workers=1, shard_size=3, progress=False)


def test_goal_frame_is_the_observation_at_the_end_of_its_subaction(small):
    ds = open_dataset(small)
    names = load_problem(PROBLEM).block_names
    checked = 0
    with h5py.File(ds.shards[0], "r") as f:
        seeds = f["trials/seed"][:]
        for k in range(0, f["frames/label"].shape[0], 4):
            g = int(f["frames/goal"][k])
            t = int(f["frames/trial"][k])
            world = World(load_problem(PROBLEM, seed=int(seeds[t])))
            held = int(f["state/held"][g])
            state = WorldState(q=f["state/q"][g], gripper=float(f["state/gripper"][g]),
                               object_poses={n: f["state/block_poses"][g][i] for i, n in enumerate(names)},
                               held=None if held < 0 else names[held], grasp=None if held < 0 else f["state/grasp"][g])
            image = world.render(state)
            assert np.abs(image.astype(int) - f["obs/image"][g].astype(int)).mean() < 0.5
            assert np.allclose(world.fk(state.q)[:3, 3], f["obs/ee_pose"][g][:3], atol=1e-5)
            checked += 1
    assert checked >= 2


def test_every_kind_of_failure_arises_from_the_world():
    load = lambda s: load_problem(PROBLEM, seed=s)
    kinds = set()
    noisy = Expert(load, ExpertConfig(goal_xy_noise=0.03, goal_yaw_noise=0.3))  # grasps miss, fingers hit
    careless = Expert(load, ExpertConfig(goal_xy_noise=0.004, goal_yaw_noise=0.05, place_xy_noise=0.05))  # drops
    for n in range(40):
        for expert in (noisy, careless):
            kinds.add(expert.run(trial_seed(11, n)).failure)
        if {"contact", "grasp", "drop"} <= kinds:
            break
    hurried = Expert(load, ExpertConfig(goal_xy_noise=0.0, goal_yaw_noise=0.0, trial_time_limit_s=2.0))
    kinds.add(hurried.run(trial_seed(11, 0)).failure)
    assert {"contact", "grasp", "drop", "time_out"} <= kinds, kinds


def test_local_ray_backend_makes_the_same_dataset(small, tmp_path):
    ray = pytest.importorskip("ray", reason="the Ray backend is an optional extra: pip install -e '.[ray]'")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    try:
        generate(PROBLEM, tmp_path / "ray", 8, seed=5, shard_size=3, ray_address=None, progress=False)
    finally:
        ray.shutdown()
    assert same(shard_arrays(small), shard_arrays(tmp_path / "ray"))


def test_an_out_that_names_a_file_is_one_line_and_exit_2(tmp_path):
    a_file = tmp_path / "notes.txt"
    a_file.write_text("kept\n")
    for out, message in ((a_file, "--out names an existing file, not a dataset directory"),
                         (a_file / "ds", "cannot make the dataset directory")):
        r = subprocess.run([sys.executable, "-m", "tamp.datagen", PROBLEM, "--trials", "2", "--out", str(out),
                            "--workers", "1"], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
        assert r.stderr.startswith(f"error: {out}: {message}") and len(r.stderr.splitlines()) == 1, r.stderr
    assert a_file.read_text() == "kept\n"


# ---- a full disk, one writer at a time, workers that die with their run ------------------------------

def test_a_shard_write_on_a_full_disk_leaves_no_temporary_and_the_old_file(tmp_path, monkeypatch):
    import errno
    import os

    from tamp import fileio
    from tamp.datagen import store

    target = tmp_path / "shard_00000.h5"
    target.write_bytes(b"old")

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(fileio.os, "fsync", full)
    with pytest.raises(OSError) as info:
        fileio.write_bytes_atomic(target, b"new")
    assert store.is_disk_full(info.value)
    assert target.read_bytes() == b"old" and sorted(p.name for p in tmp_path.iterdir()) == ["shard_00000.h5"]
    assert store.is_disk_full(RuntimeError("Can't decrement id ref count (file write failed: errno = 28, "
                                           "error message = 'No space left on device')"))  # HDF5's form
    assert not store.is_disk_full(OSError(errno.EACCES, "Permission denied"))


def test_a_full_disk_stops_the_run_with_one_line_and_keeps_the_finished_shards(small, tmp_path, monkeypatch):
    import errno

    from tamp.cli import UserError
    from tamp.datagen import run

    real, calls = run.write_shard, []

    def fills_up(*args, **kw):
        calls.append(1)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(*args, **kw)

    monkeypatch.setattr(run, "write_shard", fills_up)
    out = tmp_path / "full"
    with pytest.raises(UserError) as info:
        generate(PROBLEM, out, 8, seed=5, workers=1, shard_size=3, progress=False)
    assert str(info.value).startswith(f"{out}: no space left on device")
    assert len(open_dataset(out).shards) == 1 and not list(out.glob(".*.tmp"))  # the first shard is kept
    monkeypatch.setattr(run, "write_shard", real)
    generate(PROBLEM, out, 8, seed=5, workers=1, shard_size=3, progress=False)  # space again: resumes
    assert same(shard_arrays(small), shard_arrays(out))


def test_a_file_size_limit_stops_datagen_in_one_line_and_the_same_command_resumes(small, tmp_path):
    """`ulimit -f` (RLIMIT_FSIZE) under the CLI: the kernel's EFBIG on the second shard ends the run in
    one line naming that shard and the reason (exit 2, no traceback); the first shard is kept, and the
    same command without the limit resumes to the dataset of an uninterrupted run."""
    import resource

    sizes = [e["bytes"] for e in sorted(open_dataset(small).manifest["shards"], key=lambda e: e["index"])]
    assert sizes[1] > sizes[0] > 10_000, sizes  # the limit below lets shard 0 (and the manifest) through, not 1
    out = tmp_path / "limited"
    cmd = _cli_generate(out, 8, "--workers", "1", "--shard-size", "3")
    hard = resource.getrlimit(resource.RLIMIT_FSIZE)[1]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300,
                       preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (sizes[0] + 1, hard)))
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    lines = [l for l in r.stderr.splitlines() if l.startswith("error:")]
    assert lines == [f"error: {out / 'shard_00001.h5'}: cannot write the file (File too large; over the process's "
                     f"file-size limit, ulimit -f); the 1 shard finished before is kept in {out} (fix that and run "
                     "the same command again to resume)"], r.stderr
    assert [e["file"] for e in open_dataset(out).manifest["shards"]] == ["shard_00000.h5"]
    assert not list(out.glob(".*.tmp"))
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert same(shard_arrays(small), shard_arrays(out))


def test_a_full_disk_under_local_workers_cancels_the_jobs_not_started(tmp_path, monkeypatch):
    import errno

    from tamp.cli import UserError
    from tamp.datagen import run

    real, calls = run.write_json_atomic, []

    def fills_up(path, data):  # the manifest after the first shard meets the full disk
        calls.append(1)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, data)

    monkeypatch.setattr(run, "write_json_atomic", fills_up)
    out = tmp_path / "full"
    with pytest.raises(UserError, match="no space left on device"):
        generate(PROBLEM, out, 12, seed=5, workers=2, shard_size=1, progress=False)
    assert len(list(out.glob("shard_*.h5"))) < 12  # the rest was cancelled, not run to the end
    assert len(open_dataset(out).shards) == 0  # the manifest is the one written before the failure


def _cli_generate(out, trials, *extra):
    return [sys.executable, "-m", "tamp.datagen", PROBLEM, "--trials", str(trials), "--out", str(out), "--seed", "5",
            *extra]


def _wait_for(condition, timeout=120.0, step=0.05):
    deadline = time.time() + timeout
    while not condition():
        assert time.time() < deadline, "timed out"
        time.sleep(step)


def test_a_second_writer_of_one_dataset_is_refused_naming_the_lock(tmp_path):
    out = tmp_path / "ds"
    first = subprocess.Popen(_cli_generate(out, 300, "--workers", "1", "--shard-size", "3"), cwd=ROOT,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: (out / "manifest.json").exists() or first.poll() is not None)
        assert first.poll() is None
        second = subprocess.run(_cli_generate(out, 300, "--workers", "1", "--shard-size", "3"), cwd=ROOT,
                                capture_output=True, text=True, timeout=120)
        assert first.poll() is None, "the first run ended before the second one could meet it"
    finally:
        first.kill()
        first.wait()
    assert second.returncode == 2 and "Traceback" not in second.stderr, second.stderr
    assert second.stderr.strip() == (f"error: {out / '.datagen.lock'}: another datagen run (pid {first.pid}) is "
                                     "writing this dataset; wait for it to end or choose another --out")


def test_the_lock_file_of_a_dead_run_blocks_nothing(small):
    (small / ".datagen.lock").write_text("999999999\n")  # left by a run that was killed
    m = generate(PROBLEM, small, 8, seed=5, workers=1, shard_size=3, progress=False)
    assert m["counts"]["trials"] == 8


def test_a_worker_writes_no_shard_once_its_run_has_died(monkeypatch):
    import os

    from tamp.datagen import run

    assert not run.parent_is_gone()  # not a worker
    monkeypatch.setattr(run, "_PARENT", os.getppid())
    assert not run.parent_is_gone()
    monkeypatch.setattr(run, "_PARENT", os.getppid() + 1)  # its parent is no longer the one that started it
    assert run.parent_is_gone()


def _workers_of(pid: int) -> list[int]:
    """The pids of the multiprocessing workers whose parent is `pid` (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == pid and b"spawn_main" in cmdline:
            found.append(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc; PR_SET_PDEATHSIG is Linux's")
def test_local_workers_die_with_a_killed_run_and_write_nothing_after_it(tmp_path):
    import signal

    out = tmp_path / "ds"
    parent = subprocess.Popen(_cli_generate(out, 60, "--workers", "2", "--shard-size", "1"), cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: list(out.glob("shard_*.h5")) or parent.poll() is not None)
        workers = _workers_of(parent.pid)
        assert parent.poll() is None and workers, "no running workers to test"
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait()
    time.sleep(0.3)
    at_death = sorted(p.name for p in out.glob("shard_*.h5"))
    _wait_for(lambda: not any(_alive(w) for w in workers), timeout=10)
    time.sleep(2.0)  # a worker of the old kind would be writing its next shards now
    assert sorted(p.name for p in out.glob("shard_*.h5")) == at_death
    assert len(at_death) < 60


def test_a_contact_sheet_that_cannot_be_written_is_one_line(small, tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    sheet = a_file / "sheet.png"
    r = subprocess.run([sys.executable, "-m", "tamp.datagen", "--stats", str(small), "--sheet", str(sheet)], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.startswith(f"error: {sheet}: cannot write the contact sheet") and len(r.stderr.splitlines()) == 1


def test_records_store_each_objects_colour_pose_and_the_frames_object_by_index(tmp_path):
    """On stack_random (a few of ten palette colours per world): the manifest's object order, NaN for the
    objects a world lacks, each present object's palette RGBA, and each frame's object/target indices
    agreeing with its label; a shard written before these columns existed reads as NaN / -1."""
    from tamp.datagen.store import object_columns
    from tamp.schema import PALETTE

    problem = str(ROOT / "problems" / "stack_random.yaml")
    m = generate(problem, tmp_path / "ds", 3, seed=1, workers=1, shard_size=3, progress=False)
    names = m["objects"]
    assert names == list(load_problem(problem).possible_blocks) and len(m["label_vocabulary"]) == 1 + 9 * len(names)
    shard = next((tmp_path / "ds").glob("shard_*.h5"))
    with h5py.File(shard, "r") as f:
        cols = object_columns(f)
        poses, trial_of = f["state/block_poses"][:], f["obs/trial"][:]
        labels = [m["label_vocabulary"][i] for i in f["frames/label"][:]]
        starts, seeds = f["frames/start"][:], f["trials/seed"][:]
    for t, seed in enumerate(seeds):
        world = load_problem(problem, seed=int(seed))
        rows = trial_of == t
        for i, name in enumerate(names):
            if name in world.block_names:
                assert np.allclose(cols["object_rgba"][rows, i], PALETTE[name]) and np.isfinite(poses[rows, i]).all()
            else:
                assert np.isnan(cols["object_rgba"][rows, i]).all() and np.isnan(poses[rows, i]).all()
    assert labels
    for label, obj, target, start in zip(labels, cols["object"], cols["target"], starts):
        if label.startswith("pick("):
            assert label.startswith(f"pick({names[obj]}):") and target == -1
        else:
            assert label.startswith(f"place(on={names[target]}):") and obj >= 0 and obj != target
        assert np.isfinite(poses[start, obj]).all()
    old = tmp_path / "old.h5"  # the same shard without the new columns, as older datagen wrote it
    with h5py.File(shard, "r") as src, h5py.File(old, "w") as dst:
        for group in ("obs", "state", "frames", "trials"):
            src.copy(group, dst)
        del dst["state/object_rgba"], dst["frames/object"], dst["frames/target"]
    with h5py.File(old, "r") as f:
        cols_old = object_columns(f)
    assert np.isnan(cols_old["object_rgba"]).all() and (cols_old["object"] == -1).all()
    assert cols_old["object_rgba"].shape == cols["object_rgba"].shape


def test_each_trial_stores_its_goal_and_the_expert_settings_are_in_the_manifest(tmp_path):
    from tamp.datagen.store import object_columns
    from tamp.domains.stack.prompts import parse_goal

    out = tmp_path / "random"
    m = generate(str(ROOT / "problems" / "stack_random.yaml"), out, 2, seed=3, workers=1, shard_size=2,
                 expert=ExpertConfig(goal_bias=0.7), progress=False)
    assert m["expert"]["goal_bias"] == 0.7
    with h5py.File(out / "shard_00000.h5", "r") as f:
        goals = object_columns(f)["goal"]
        seeds = f["trials/seed"][:]
    for text, seed in zip(goals, seeds):
        assert parse_goal(text) == load_problem(ROOT / "problems" / "stack_random.yaml", seed=int(seed)).goal


def test_cli_expert_settings_are_checked_in_one_line(tmp_path):
    for flag, words in (("bogus=1", "goal_bias"), ("goal_bias=high", "not a float"), ("goal_bias", "KEY=VALUE")):
        proc = subprocess.run([sys.executable, "-m", "tamp.datagen", PROBLEM, "--trials", "1", "--out",
                               str(tmp_path / "x"), "--expert", flag], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and words in lines[0], proc.stderr
    assert not (tmp_path / "x").exists()
