"""Generate a demonstration dataset: seeded trials in shards, on local processes or Ray tasks.

The trials of shard i are trials [i*S, (i+1)*S) and trial n's world and expert are seeded by
(base seed, n) alone, so the dataset is the same whatever the number of workers or the backend.
"""
from __future__ import annotations

import ctypes
import hashlib
import multiprocessing
import os
import signal
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..errors import UserError
from ..registry import domain_of
from ..fileio import WriteError
from ..problem import load_problem
from .store import FORMAT, MANIFEST, VERSION, DatasetError, check_shard, is_disk_full, read_manifest, shard_name, \
    write_json_atomic, write_shard, writer_lock


def trial_seed(base_seed: int, n: int) -> int:
    """The seed of trial n: independent streams for every (base seed, trial) pair."""
    return int(np.random.SeedSequence([int(base_seed), int(n)]).generate_state(1, np.uint32)[0])


# ---- local worker processes die with the run that started them ------------------------------------

PR_SET_PDEATHSIG = 1  # linux/prctl.h
_PARENT: int | None = None  # in a local worker process: the pid of the run that started it


def _worker_init(parent: int) -> None:
    """Initializer of each local worker: ask Linux to SIGKILL it when its parent dies (prctl
    PR_SET_PDEATHSIG), and remember the parent, so that a worker of a killed run writes nothing."""
    global _PARENT
    _PARENT = parent
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the check before each write remains
            pass
    if parent_is_gone():  # the parent died before prctl took effect
        os._exit(1)


def parent_is_gone() -> bool:
    """In a local worker: whether the run that started it has died (the worker then has another
    parent). Always False outside local workers."""
    return _PARENT is not None and os.getppid() != _PARENT


def make_shard(job: dict) -> dict:
    """Run one shard's trials and write it (in a worker process); a worker whose run has died
    exits without writing."""
    problem_path = job["problem"]
    domain = domain_of(load_problem(problem_path, seed=0))
    expert = domain.make_expert(lambda s: load_problem(problem_path, seed=s), domain.expert_config(**job["expert"]))
    trials = [expert.run(trial_seed(job["seed"], n)) for n in range(job["lo"], job["hi"])]
    if parent_is_gone():
        os._exit(1)
    return write_shard(Path(job["out"]) / shard_name(job["index"]), job["index"], trials, tuple(job["vocab"]),
                       tuple(job["blocks"]), (job["lo"], job["hi"]))


def _new_manifest(problem_path: str, problem_sha: str, seed: int, trials: int, shard_size: int, vocab, expert) -> dict:
    return {"format": FORMAT, "version": VERSION, "problem": problem_path, "problem_sha256": problem_sha,
            "seed": seed, "trials_requested": trials, "shard_size": shard_size, "label_vocabulary": list(vocab),
            "expert": expert, "trial_seeds": "numpy SeedSequence([seed, n]).generate_state(1, uint32)[0]",
            "shards": [], "counts": {"trials": 0, "successes": 0, "frames": 0}}


def _recount(m: dict) -> None:
    m["shards"].sort(key=lambda e: e["index"])
    m["counts"] = {"trials": sum(e["n_trials"] for e in m["shards"]),
                   "successes": sum(e["n_successes"] for e in m["shards"]),
                   "frames": sum(e["n_frames"] for e in m["shards"])}


def generate(problem_path: str, out: str | os.PathLike, trials: int, *, seed: int = 0, workers: int | None = None,
             shard_size: int = 25, ray_address: str | None | bool = False, expert: ExpertConfig | None = None,
             progress: bool = True) -> dict:
    """Make (or resume) a dataset of `trials` trials in `out`; returns the manifest.

    The problem file's domain supplies the expert, the label vocabulary and the stored objects;
    `expert` is that domain's expert settings (its defaults when None). One run at a time writes a
    dataset (DatasetError naming the lock file otherwise). A file that cannot be written (a full disk,
    a file-size limit: any OSError of a shard or manifest write) stops the run with a one-line
    UserError naming the file and the reason; the shards finished before it stay listed, so the same
    call resumes."""
    out = Path(out)
    problem = load_problem(problem_path, seed=0)  # validates the file (ProblemError -> exit 2)
    domain = domain_of(problem)
    if domain.make_expert is None:
        raise UserError(f"{problem_path}: the {domain.name!r} domain has no demonstrating expert")
    if out.exists() and not out.is_dir():
        raise UserError(f"{out}: --out names an existing file, not a dataset directory; choose another --out")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UserError(f"{out}: cannot make the dataset directory ({err.strerror or err})") from None
    with writer_lock(out):
        try:
            return _fill(problem_path, problem, domain, out, trials, seed, workers, shard_size, ray_address,
                         asdict(expert or domain.expert_config()), progress)
        except (OSError, RuntimeError) as err:
            if isinstance(err, WriteError):
                what = str(err)
            elif is_disk_full(err):
                what = f"{out}: no space left on device"
            else:
                raise
            raise UserError(f"{what}; {_kept(out)} (fix that and run the same command again to resume)") from None


def _kept(out: Path) -> str:
    """What a stopped run leaves: "the N shards finished before are kept" (as the manifest lists them)."""
    try:
        n = len(read_manifest(out)["shards"])
    except (DatasetError, OSError, KeyError):
        n = 0
    return f"the {n} shard{'s' if n != 1 else ''} finished before {'are' if n != 1 else 'is'} kept in {out}"


def _fill(problem_path, problem, domain, out: Path, trials: int, seed: int, workers, shard_size: int,
          ray_address, expert_cfg: dict, progress: bool) -> dict:
    """generate's work, under the dataset's writer lock."""
    problem_sha = hashlib.sha256(Path(problem_path).read_bytes()).hexdigest()
    vocab = domain.vocabulary(problem)
    for stale in out.glob(".*.tmp"):  # half-written shards or manifests of an interrupted run
        stale.unlink()
    if (out / MANIFEST).exists():
        m = read_manifest(out)
        same = (m["problem_sha256"] == problem_sha and m["seed"] == seed and m["shard_size"] == shard_size
                and m["expert"] == expert_cfg)
        if not same:
            raise UserError(f"{out}: holds a dataset of another problem file, seed, shard size or expert; "
                            "choose another --out")
        kept = []
        for e in m["shards"]:
            try:
                check_shard(out, e)
                kept.append(e)
            except DatasetError:
                pass  # regenerated below
        m["shards"] = kept
        m["trials_requested"] = max(trials, m["trials_requested"])
    else:
        m = _new_manifest(str(problem_path), problem_sha, seed, trials, shard_size, vocab, expert_cfg)
        m["camera"] = asdict(problem.camera)  # lets training project world states into the images
        m["domain"] = domain.name  # lets training choose the domain's pose encoding
        if isinstance(getattr(problem, "robot", None), str):  # the arm (a stacking problem's): its images show it
            m["robot"] = problem.robot
        m["objects"] = list(domain.object_names(problem))  # the order of state/block_poses and object_rgba
    done = {e["index"] for e in m["shards"]}
    n_shards = (trials + shard_size - 1) // shard_size
    jobs = [{"problem": str(problem_path), "index": i, "lo": i * shard_size, "hi": min(trials, (i + 1) * shard_size),
             "seed": seed, "out": str(out), "vocab": list(vocab), "blocks": list(domain.object_names(problem)),
             "expert": expert_cfg} for i in range(n_shards) if i not in done]
    _recount(m)
    write_json_atomic(out / MANIFEST, m)
    bar = tqdm(total=trials, initial=m["counts"]["trials"], unit="trial", disable=not progress, desc="trials")

    def finished(entry: dict) -> None:
        m["shards"].append(entry)
        _recount(m)
        write_json_atomic(out / MANIFEST, m)
        c = m["counts"]
        bar.update(entry["n_trials"])
        bar.set_postfix(successes=c["successes"], rate=f"{c['successes'] / max(1, c['trials']):.0%}")

    try:
        if ray_address is not False:
            _run_ray(jobs, ray_address, finished)
        elif (workers or os.cpu_count() or 1) == 1:
            for job in jobs:
                finished(make_shard(job))
        else:
            _run_local(jobs, workers or os.cpu_count() or 1, finished)
    finally:
        bar.close()
    return m


def _run_local(jobs: list[dict], workers: int, finished) -> None:
    """The shard jobs on local worker processes, which die with this process. The first failure
    (a full disk) cancels the jobs not started and is raised once the running ones end."""
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                               initargs=(os.getpid(),))
    try:
        for fut in as_completed([pool.submit(make_shard, j) for j in jobs]):
            finished(fut.result())
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _run_ray(jobs: list[dict], address: str | None, finished) -> None:
    """The same shard jobs as Ray tasks (a local Ray instance when address is None)."""
    from ..parallel import ray_results

    for entry in ray_results(make_shard, [(j,) for j in jobs], address):
        finished(entry)