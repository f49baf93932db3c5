"""The physics check's fast path against the full simulation, on a corpus of plans: the same verdict, and the time.

    python benchmarks/physics_fast.py --rows runs/physics_corpus.jsonl [--ours 40] [--drake-tamp DIR --per-set 6]
    python benchmarks/physics_fast.py --rows runs/physics_corpus.jsonl --report

Each base plan (our problem families' held-out worlds and the scene generator's held-out scenes, planned with the
default sampler; drake-tamp's test problems with the geometric sampler under PDDL search) is simulated as planned
and in three variants made to fail: its first place's support moved 3 cm (`support_moved`), its first place
releasing the block 2 cm above its rest (`release_raised`), and its first picked block nudged 2 cm before the
arm's approach (`block_nudged`). Every plan runs in `sim.simulate(fast=False)` (every block free through every
step) and `fast=True` (the blocks at rest locked, `sim_quiet`), alternately, and its row holds both verdicts and
both wall times. Rows are appended to --rows as they are done (a cut run resumes). The report prints each
plan's two verdicts side by side, the rows whose verdicts differ, and the median paired time ratio.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OUR_FAMILIES = ("stack_obstacle", "stack_random", "tower3", "stack_broad")
VARIANTS = ("as_planned", "support_moved", "release_raised", "block_nudged")
SUPPORT_SHIFT_M = 0.03
RELEASE_RISE_M = 0.02
NUDGE_M = 0.02


def base_jobs(ours: int, drake_tamp: str | None, per_set: int) -> list[dict]:
    """The base plans to make, alternating between the two kinds (so that a cut run has both): `ours` worlds
    spread over our families and the scene generator (held-out seeds), and `per_set` problems of each
    drake-tamp test set, evenly spaced."""
    kinds = (*OUR_FAMILIES, "user_scene")
    mine = [{"source": kinds[i % len(kinds)], "seed": 200000 + i // len(kinds)} for i in range(ours)]
    theirs = []
    if drake_tamp:
        from blocksworld import evenly_spaced, interleave, problem_sets  # a sibling script

        sets = {name: evenly_spaced(files, per_set) for name, files in problem_sets(drake_tamp).items()}
        theirs = [{"source": f"drake-tamp/{name}", "seed": 0, "file": str(path)} for name, path in interleave(sets)]
    jobs = []
    for i in range(max(len(mine), len(theirs))):
        jobs += mine[i:i + 1] + theirs[i:i + 1]
    return jobs


def load(job: dict):
    from tamp.domains.stack.scene_generator import load_user_scene
    from tamp.problem import load_problem

    if job["source"] == "user_scene":
        return load_user_scene(job["seed"], split="test")
    if "file" in job:
        return load_problem(job["file"])
    return load_problem(str(ROOT / "problems" / f"{job['source']}.yaml"), seed=job["seed"], split="test")


def plan_for(job: dict, problem, time_limit: float):
    """The plan of a base job (None when none is found within the limit)."""
    from tamp.solver import solve

    if "file" in job:
        r = solve(problem, "geometric", seed=job["seed"], search="pddl", verify="kinematic",
                  plan_time_limit_s=time_limit, max_iterations=10**9)
    else:
        r = solve(problem, seed=job["seed"], verify="kinematic", plan_time_limit_s=time_limit)
    return r.plan if r.success and r.plan is not None and r.plan.steps else None


def first_step(plan, kind: str, sub: str | None = None):
    for i, s in enumerate(plan.steps):
        if s.action.kind == kind and (sub is None or s.label.endswith(":" + sub)):
            return i, s
    return None, None


def variant(world, problem, plan, name: str):
    """(start state, plan) of a variant, or None when the plan has no step it changes."""
    state = world.initial_state()
    poses = {n: np.array(P) for n, P in state.object_poses.items()}
    if name == "as_planned":
        return state, plan
    if name == "support_moved":
        _, place = first_step(plan, "place")
        if place is None or place.action.target not in poses:
            return None
        poses[place.action.target][0, 3] += SUPPORT_SHIFT_M
        return replace(state, object_poses=poses), plan
    if name == "block_nudged":
        _, pick = first_step(plan, "pick")
        if pick is None:
            return None
        poses[pick.action.block][1, 3] += NUDGE_M
        return replace(state, object_poses=poses), plan
    if name == "release_raised":  # the descent of the first place split where the TCP is 2 cm above its end:
        i, step = first_step(plan, "place", "add_to_stack")  # the rest of it runs with the gripper open
        if step is None or step.trajectory is None:
            return None
        tr = step.trajectory
        z = np.array([world.fk(q)[2, 3] for q in tr.q])
        k = int(np.nonzero(z >= z[-1] + RELEASE_RISE_M)[0][-1]) if np.any(z >= z[-1] + RELEASE_RISE_M) else 0
        if k == 0 or k >= len(tr.t) - 1:
            return None
        head = replace(tr, t=tr.t[:k + 1], q=tr.q[:k + 1], qd=tr.qd[:k + 1])
        tail = replace(tr, t=tr.t[k:] - tr.t[k], q=tr.q[k:], qd=tr.qd[k:])
        opened = plan.steps[i + 1].gripper
        label = step.label.rsplit(":", 1)[0] + ":open_gripper"
        steps = (*plan.steps[:i], replace(step, trajectory=head),
                 replace(step, label=label, gripper=opened, trajectory=tail), *plan.steps[i + 1:])
        return state, replace(plan, steps=steps)
    raise ValueError(name)


def simulate_both(problem, plan, state) -> dict:
    from tamp.domains.stack import sim

    out = {}
    for fast in (False, True):
        t0 = time.perf_counter()
        try:
            res = sim.simulate(problem, plan, state, record=False, fast=fast)
            verdict = (bool(res.success), res.reason)
        except Exception as err:  # a run that cannot be simulated: its verdict is the error, compared alike
            verdict = (False, f"error: {type(err).__name__}: {err}")
        out["fast" if fast else "full"] = {"wall_s": time.perf_counter() - t0, "success": verdict[0],
                                           "reason": verdict[1]}
    return out


def read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def key(job: dict) -> str:
    return f"{job['source']}:{job.get('file', '')}:{job['seed']}"


def report(rows: list[dict]) -> int:
    done = [r for r in rows if "full" in r]
    same = [r for r in done if (r["full"]["success"], r["full"]["reason"]) == (r["fast"]["success"], r["fast"]["reason"])]
    ok_same = [r for r in done if r["full"]["success"] == r["fast"]["success"]]
    print(f"{'plan':<56} {'variant':<15} {'full':<40} {'fast':<40} {'ratio':>6}")
    for r in done:
        name = Path(r["key"].split(":")[1]).stem or r["key"]
        f, q = r["full"], r["fast"]
        fv = "verified" if f["success"] else f["reason"][:38]
        qv = "verified" if q["success"] else q["reason"][:38]
        print(f"{name[:56]:<56} {r['variant']:<15} {fv:<40} {qv:<40} {q['wall_s'] / f['wall_s']:6.2f}")
    failing = sum(1 for r in done if not r["full"]["success"])
    ratios = [r["fast"]["wall_s"] / r["full"]["wall_s"] for r in done]
    print(f"\n{len(done)} plans, {failing} failing in the full simulation; the same verdict (pass/fail) on "
          f"{len(ok_same)}, the same reason too on {len(same)}")
    for v in VARIANTS:
        mine = [r for r in done if r["variant"] == v]
        if mine:
            print(f"  {v}: {len(mine)} plans, {sum(not r['full']['success'] for r in mine)} failing in full, "
                  f"{sum(r['full']['success'] == r['fast']['success'] for r in mine)} with the same verdict")
    for kind, mine in (("ours", [r for r in done if not r["key"].startswith("drake-tamp")]),
                       ("drake-tamp", [r for r in done if r["key"].startswith("drake-tamp")])):
        if mine:
            rs = [r["fast"]["wall_s"] / r["full"]["wall_s"] for r in mine]
            print(f"  {kind}: {len(mine)} plans, fast / full median {statistics.median(rs):.2f}, total "
                  f"{sum(r['fast']['wall_s'] for r in mine):.0f} s against {sum(r['full']['wall_s'] for r in mine):.0f} s")
    if ratios:
        print(f"fast / full wall time, paired: median {statistics.median(ratios):.2f} "
              f"(range {min(ratios):.2f}-{max(ratios):.2f}); total {sum(r['fast']['wall_s'] for r in done):.0f} s "
              f"against {sum(r['full']['wall_s'] for r in done):.0f} s")
    for r in done:
        if r["full"]["success"] != r["fast"]["success"]:
            print(f"DIFFERENT: {r['key']} {r['variant']}: full {r['full']['reason']!r}, fast {r['fast']['reason']!r}")
    return 0 if len(ok_same) == len(done) else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", required=True, help="JSONL file of rows, appended to (a cut run resumes)")
    ap.add_argument("--ours", type=int, default=40, help="base plans of our families and scene generator")
    ap.add_argument("--drake-tamp", help="drake-tamp's data_generation folder (their test sets)")
    ap.add_argument("--per-set", type=int, default=6, help="drake-tamp problems per test set")
    ap.add_argument("--time-limit", type=float, default=60.0, help="planning seconds per base plan")
    ap.add_argument("--report", action="store_true", help="print the table of the rows in --rows, run nothing")
    args = ap.parse_args(argv)
    path = Path(args.rows)
    if args.report:
        return report(read_rows(path))
    from tqdm import tqdm

    from tamp.registry import domain_of

    done = {(r["key"], r["variant"]) for r in read_rows(path)}
    jobs = [j for j in base_jobs(args.ours, args.drake_tamp, args.per_set)
            if any((key(j), v) not in done for v in VARIANTS)]
    path.parent.mkdir(parents=True, exist_ok=True)
    for job in tqdm(jobs, unit="plan", desc="corpus"):
        problem = load(job)
        plan = plan_for(job, problem, args.time_limit)
        rows = []
        if plan is None:
            rows = [{"key": key(job), "variant": v, "no_plan": True} for v in VARIANTS]
        else:
            world = domain_of(problem).make_world(problem)
            for v in VARIANTS:
                made = variant(world, problem, plan, v)
                if made is None:
                    rows.append({"key": key(job), "variant": v, "not_applicable": True})
                    continue
                rows.append({"key": key(job), "variant": v, "blocks": len(problem.blocks),
                             **simulate_both(problem, made[1], made[0])})
        with path.open("a") as fh:
            for r in rows:
                fh.write(json.dumps(r) + "\n")
    return report(read_rows(path))


if __name__ == "__main__":
    sys.exit(main())
