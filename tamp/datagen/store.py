"""Demonstration files: sharded HDF5 with a JSON manifest; atomic shards, resumable runs.

Layout of DIR:
  manifest.json        format, version, problem file and its sha256, seeds, label vocabulary,
                       expert settings, the list of finished shards (with sha256) and counts
  shard_00000.h5 ...   one per `shard_size` consecutive trials, each built in memory, written to
                       a temporary name and renamed into place only when complete
                       (tamp.fileio.write_bytes_atomic)
  .datagen.lock        held (flock) by the one run that writes the dataset; holds its pid

In a shard, observations are stored once (obs/*, with the world state that produced each one
in state/*), and frames (one per sub-action) index their start and goal observations.

Objects are indexed in the manifest's order (``objects``; the domain's `object_names`, the same for
every world of the problem file): ``state/block_poses`` (M, n, 4, 4) holds NaN for an object absent
from a trial's world, ``state/object_rgba`` (M, n, 4) each object's colour (NaN when absent or
unknown), ``frames/object`` and ``frames/target`` the index of the frame's option's object and of its
target (-1: none), ``trials/goal`` each trial's goal as the domain writes it ("" when unknown). Shards
written before these four (``object_rgba``, ``frames/object``,
``frames/target``, ``trials/goal``) existed lack them and read as before; `object_columns` gives NaN / -1 / ""
for them.
"""
from __future__ import annotations

import errno
import hashlib
import io
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ..fileio import write_bytes_atomic, write_text_atomic
from ..registry import DEFAULT_DOMAIN, get_domain
from ..state import WorldState, gripper_opening
from .records import Trial

FORMAT = "tamp-demonstrations"
VERSION = 1
MANIFEST = "manifest.json"
LOCK = ".datagen.lock"
COMPRESSION = dict(compression="gzip", compression_opts=4, shuffle=True)
ABSENT_POSE = np.full((4, 4), np.nan)  # state/block_poses of an object not in a trial's world


class DatasetError(Exception):
    """A dataset directory or shard that cannot be used; the message names the file."""


def is_disk_full(err: BaseException) -> bool:
    """Whether an error is a full disk (or quota): errno ENOSPC / EDQUOT, or HDF5's text of it."""
    if isinstance(err, OSError) and err.errno in (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)):
        return True
    return "No space left on device" in str(err) or "errno = 28," in str(err)


@contextmanager
def writer_lock(root: Path) -> Iterator[Path]:
    """Hold the dataset's writer lock (ROOT/.datagen.lock, flock) for the duration of the `with`; DatasetError naming
    the lock file (and the pid of its holder) when another process holds it. The kernel drops the
    lock when its holder exits, however it exits, so a lock file left by a dead run blocks nothing."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield Path(root) / LOCK
        return
    path = Path(root) / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)  # not inherited by worker processes
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
            by = f" (pid {holder})" if holder.isdigit() else ""
            raise DatasetError(f"{path}: another datagen run{by} is writing this dataset; wait for it to end "
                               "or choose another --out") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        os.close(fd)  # releases the lock


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def shard_name(index: int) -> str:
    return f"shard_{index:05d}.h5"


def write_json_atomic(path: Path, data: dict) -> None:
    """Write `data` as indented JSON to `path` atomically (tamp.fileio; a failure is a WriteError)."""
    write_text_atomic(path, json.dumps(data, indent=1))


def write_shard(path: Path, index: int, trials: list[Trial], vocab: tuple[str, ...], object_names: tuple[str, ...],
                trial_range: tuple[int, int]) -> dict:
    """Write trials to `path` atomically; returns the shard's manifest entry."""
    label_index = {l: i for i, l in enumerate(vocab)}
    obs_rows, frame_rows = [], []
    for t_i, tr in enumerate(trials):
        base = len(obs_rows)
        for obs, st in tr.observations:
            obs_rows.append((t_i, obs, st))
        n = len(tr.frames)
        for k, fr in enumerate(tr.frames):
            rtg = (0.99 ** (n - 1 - k)) if tr.success else 0.0
            frame_rows.append((t_i, k, label_index[fr.label], label_index[fr.prev_label], base + fr.start,
                               base + fr.goal, tr.success, rtg, _index(object_names, fr.objects, 0),
                               _index(object_names, fr.objects, 1)))
    M, F, T, nb = len(obs_rows), len(frame_rows), len(trials), len(object_names)
    buffer = io.BytesIO()  # built in memory: HDF5 never meets a full disk (its errors there are a flood)
    with h5py.File(buffer, "w") as f:
        f.attrs.update(format=FORMAT, version=VERSION, index=index, trial_lo=trial_range[0], trial_hi=trial_range[1],
                       n_trials=T, n_frames=F, n_observations=M, complete=False)
        g = f.create_group("obs")
        img = np.stack([o.image for _, o, _ in obs_rows]) if M else np.zeros((0, 64, 64, 3), np.uint8)
        g.create_dataset("image", data=img, chunks=(min(max(M, 1), 64),) + img.shape[1:], **COMPRESSION)
        g.create_dataset("ee_pose", data=np.array([o.ee_pose for _, o, _ in obs_rows], np.float32).reshape(M, 6))
        g.create_dataset("gripper", data=np.array([gripper_opening(o.gripper) for _, o, _ in obs_rows], np.float32))
        arm_dof = len(obs_rows[0][1].q) if M else 0  # the observed arm's joint count (6 for the UR5, 7 for the Panda)
        g.create_dataset("q", data=np.array([o.q for _, o, _ in obs_rows], np.float32).reshape(M, arm_dof))
        g.create_dataset("trial", data=np.array([r[0] for r in obs_rows], np.int32))
        s = f.create_group("state")
        dof = len(obs_rows[0][2].q) if M else 0  # the robot configuration's length (any robot)
        s.create_dataset("q", data=np.array([st.q for _, _, st in obs_rows], np.float64).reshape(M, dof))
        s.create_dataset("gripper", data=np.array([gripper_opening(st.gripper)  # 0: no gripper
                                                   for _, _, st in obs_rows], np.float64))
        s.create_dataset("block_poses", data=np.array(  # WorldState.object_poses (the key predates the name)
            [[st.object_poses.get(b, ABSENT_POSE) for b in object_names] for _, _, st in obs_rows],
            np.float64).reshape(M, nb, 4, 4))
        s.create_dataset("object_rgba", data=np.array(
            [[trials[t_i].object_rgba.get(b, (np.nan,) * 4) for b in object_names] for t_i, _, _ in obs_rows],
            np.float32).reshape(M, nb, 4))
        s.create_dataset("held", data=np.array(
            [-1 if st.held is None else object_names.index(st.held) for _, _, st in obs_rows], np.int8))
        s.create_dataset("grasp", data=np.array(
            [np.eye(4) if st.grasp is None else st.grasp for _, _, st in obs_rows], np.float64).reshape(M, 4, 4))
        fr = f.create_group("frames")
        cols = list(zip(*frame_rows)) if F else [[]] * 10
        for name, dtype, col in zip(("trial", "step", "label", "prev_label", "start", "goal", "success",
                                     "reward_to_go", "object", "target"),
                                    (np.int32, np.int16, np.int16, np.int16, np.int32, np.int32, np.uint8,
                                     np.float32, np.int16, np.int16), cols):
            fr.create_dataset(name, data=np.array(col, dtype))
        tg = f.create_group("trials")
        tg.create_dataset("seed", data=np.array([t.seed for t in trials], np.uint64))
        tg.create_dataset("success", data=np.array([t.success for t in trials], np.uint8))
        tg.create_dataset("failure", data=np.array([t.failure for t in trials], dtype=h5py.string_dtype()))
        tg.create_dataset("reason", data=np.array([t.reason for t in trials], dtype=h5py.string_dtype()))
        tg.create_dataset("duration_s", data=np.array([t.duration_s for t in trials], np.float32))
        tg.create_dataset("goal", data=np.array([t.goal for t in trials], dtype=h5py.string_dtype()))
        f.attrs["complete"] = True
    write_bytes_atomic(path, buffer.getbuffer())
    return {"file": path.name, "index": index, "trials": list(trial_range), "n_trials": T,
            "n_successes": int(sum(t.success for t in trials)), "n_frames": F, "n_observations": M,
            "failures": _count([t.failure for t in trials if not t.success]),
            "bytes": path.stat().st_size, "sha256": sha256_of(path)}


def _index(names: tuple[str, ...], objects: tuple[str, ...], i: int) -> int:
    """The index in `names` of the i-th of a frame's objects; -1 when it has none or the name is not stored."""
    return names.index(objects[i]) if i < len(objects) and objects[i] in names else -1


def object_columns(f: h5py.File) -> dict[str, np.ndarray]:
    """A shard's per-object columns, also from shards written before they existed: ``object_rgba``
    (M, n, 4; NaN there), ``object`` and ``target`` (F,; -1 there), ``goal`` (per trial; "" there)."""
    M, n = f["state/block_poses"].shape[:2]
    F = f["frames/label"].shape[0]
    return {"object_rgba": f["state/object_rgba"][:] if "object_rgba" in f["state"] else
            np.full((M, n, 4), np.nan, np.float32),
            "object": f["frames/object"][:] if "object" in f["frames"] else np.full(F, -1, np.int16),
            "target": f["frames/target"][:] if "target" in f["frames"] else np.full(F, -1, np.int16),
            "goal": (np.array([g.decode() if isinstance(g, bytes) else str(g) for g in f["trials/goal"][:]])
                     if "goal" in f["trials"] else np.full(f["trials/seed"].shape[0], "", dtype=object))}


def stored_q(ds: "Dataset", f: h5py.File) -> np.ndarray:
    """A shard's state/q, (M, dof): the robot configuration of every observation as today's domain holds it (rows
    written before the domain changed what its q holds go through its `migrate_q`, the one place that reads them)."""
    q = f["state/q"][:]
    migrate = get_domain(ds.manifest.get("domain", DEFAULT_DOMAIN)).migrate_q
    return q if migrate is None or not len(q) else migrate(q)


def stored_states(ds: "Dataset", shard: Path, objects: tuple[str, ...] | None = None) -> list[WorldState]:
    """Every observation's world state in one of the dataset's shards, read back as a WorldState: the robot's q
    (`stored_q`), each object's pose (those absent from the trial's world left out), what is held and its grasp;
    the gripper as stored (0.0 for a robot without one). `objects`: the names of the stored poses, in order
    (default the manifest's ``objects``; a manifest written before it has none to give)."""
    names = tuple(objects or ds.manifest.get("objects") or ())
    with h5py.File(shard, "r") as f:
        q, grip, held, grasp = stored_q(ds, f), f["state/gripper"][:], f["state/held"][:], f["state/grasp"][:]
        poses = f["state/block_poses"][:]
    if len(names) != poses.shape[1]:
        raise DatasetError(f"{shard}: {poses.shape[1]} stored object poses, {len(names)} object names "
                           "(pass the names of a dataset whose manifest has no 'objects')")
    out = []
    for i in range(len(q)):
        h = int(held[i])
        out.append(WorldState(q=q[i], gripper=float(grip[i]), held=None if h < 0 else names[h],
                              grasp=None if h < 0 else grasp[i],
                              object_poses={n: poses[i, k] for k, n in enumerate(names)
                                            if not np.isnan(poses[i, k]).any()}))
    return out


def _count(items) -> dict:
    out: dict = {}
    for x in items:
        out[x] = out.get(x, 0) + 1
    return out


def read_manifest(root: Path) -> dict:
    path = Path(root) / MANIFEST
    if not path.exists():
        raise DatasetError(f"{path}: no manifest (not a dataset directory, or nothing was written yet)")
    try:
        m = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise DatasetError(f"{path}: corrupt manifest ({err})") from None
    if m.get("format") != FORMAT or m.get("version") != VERSION:
        raise DatasetError(f"{path}: not a {FORMAT} v{VERSION} manifest")
    return m


def check_shard(root: Path, entry: dict, *, verify_hash: bool = True) -> Path:
    """The shard's path after checking it is whole: present, hash as recorded, complete, counts match."""
    path = Path(root) / entry["file"]
    if not path.exists():
        raise DatasetError(f"{path}: shard listed in the manifest is missing")
    if verify_hash and sha256_of(path) != entry["sha256"]:
        raise DatasetError(f"{path}: corrupt or truncated shard (sha256 differs from the manifest)")
    try:
        with h5py.File(path, "r") as f:
            if not f.attrs.get("complete") or int(f.attrs["n_frames"]) != entry["n_frames"]:
                raise DatasetError(f"{path}: incomplete shard")
            f["frames/label"].shape  # noqa: B018 (touch the index)
    except (OSError, KeyError) as err:
        raise DatasetError(f"{path}: unreadable shard ({err})") from None
    return path


@dataclass
class Dataset:
    """A checked dataset directory: its manifest and the paths of its whole shards."""

    root: Path
    manifest: dict
    shards: list[Path]

    @property
    def vocabulary(self) -> tuple[str, ...]:
        return tuple(self.manifest["label_vocabulary"])


def open_dataset(root: str | os.PathLike, *, verify_hash: bool = True) -> Dataset:
    """Open a dataset, rejecting (by name) any missing, corrupt or truncated shard."""
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"{root}: no such dataset directory")
    m = read_manifest(root)
    shards = [check_shard(root, e, verify_hash=verify_hash) for e in sorted(m["shards"], key=lambda e: e["index"])]
    return Dataset(root, m, shards)
