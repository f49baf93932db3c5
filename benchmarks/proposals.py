"""How close the learned sampler's pick proposals land to a feasible grasp of the right block, on unseen worlds;
with --table, why the proposals a solve tries are rejected.

Run: python benchmarks/proposals.py [--problem problems/stack_obstacle.yaml] [--split test]
         [--seeds 100000:100010] [--weights learned/weights/model.pt] [--k 8]
     python benchmarks/proposals.py --table [--problem ...] [--split test] [--seeds ...] [--sampler learned]
         [--weights W] [--verify kinematic|physics] [--workers 2] [--json-out rows.jsonl]
Prints, for the top-ranked and for the best of k proposals: the xy distance (cm) from the true block
centre (median, p90, share within the grasp tolerance tamp.domains.stack.contact.GRASP_TOL_X), the
yaw error (deg) against the block's faces modulo the quarter turn, and the share within both 1.5 cm
and 5 deg; for the top-ranked also how that share depends on the block's yaw.
--table solves each world (the default budgets and caps) and counts every proposal the search tried by
the rule that rejected it (tamp.diagnosis): per option kind, per sub-action, per block colour (picks) and
colour pair (places), per stack level (the level the block is taken from or put at: 0 = the table), and
for the held-out colours apart.
"""
import argparse
import json
from collections import Counter, defaultdict

import numpy as np
from tqdm import tqdm

from learned.sampler import LearnedGoalSampler
from learned.shipped import WEIGHTS
from tamp.cli import run_main
from tamp.domains.stack import contact as physics
from tamp.domains.stack.options import Action
from tamp.domains.stack.samplers import sampler_observation, yaw_of
from tamp.domains.stack.world import World
from tamp.problem import load_problem

POS_CM, YAW_DEG = 1.5, 5.0  # "on a feasible grasp": within 1.5 cm and 5 deg


def face_yaw_error_deg(tcp_yaw: float, block_yaw: float) -> float:
    """The angle (deg) from a top-down grasp's yaw to the nearest face-aligned grasp of a cube (mod 90 deg)."""
    d = (tcp_yaw - block_yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4
    return float(np.degrees(abs(d)))


def level_of(state, block: str, size: float, table_z: float) -> int:
    """How many blocks stand under `block` in `state` (0: on the table)."""
    return int(round((state.object_poses[block][2, 3] - table_z - size / 2) / size))


def held_out_colours(source: str) -> set[str]:
    """The colour names a problem file holds out of training (blocks.held_out_colors), by name."""
    import yaml

    try:
        blocks = (yaml.safe_load(open(source)) or {}).get("blocks", {})
    except OSError:
        return set()
    names = blocks.get("held_out_colors", []) if isinstance(blocks, dict) else []
    return {n if isinstance(n, str) else n.get("name", "") for n in names}


def table_job(job: tuple) -> dict:
    """Solve one world in this (fresh) process; return its outcome and every attempt as plain rows."""
    problem_path, split, seed, sampler_name, weights, verify = job
    from tamp.diagnosis import Diagnosis
    from tamp.solver import make_sampler, solve

    problem = load_problem(problem_path, seed=seed, **({"split": split} if split else {}))
    diagnosis = Diagnosis(attempts=[])
    sampler = make_sampler(sampler_name, seed, problem.domain, weights=weights)
    result = solve(problem, sampler, seed=seed, verify=verify, diagnosis=diagnosis)
    size, table_z = problem.blocks[0].size, problem.table.top_z
    held_out = held_out_colours(problem.source)
    rows = []
    for state, action, ok, kind in diagnosis.attempts:
        if action.kind == "pick":
            level, pair = level_of(state, action.block, size, table_z), action.block
        else:
            level, pair = level_of(state, action.target, size, table_z) + 1, f"{action.block} on {action.target}"
        names = {action.block, action.target} - {None}
        rows.append({"option": action.kind, "pair": pair, "level": level, "ok": ok, "kind": kind,
                     "held_out": any(n.split("_")[0] in held_out for n in names)})
    return {"seed": seed, "success": result.success, "solved": result.solved, "reason": result.reason,
            "stats": result.stats.as_dict(), "attempts": rows, "execution": diagnosis.execution}


def print_table(results: list[dict]) -> None:
    """The rejection table: rows are groups of attempts, columns the rules."""
    attempts = [a for r in results for a in r["attempts"]]
    kinds = [k for k, _ in Counter(a["kind"] for a in attempts if not a["ok"]).most_common()]
    groups: dict[str, list] = defaultdict(list)
    for a in attempts:
        groups["all"].append(a)
        groups[a["option"]].append(a)
        groups[f"{a['option']} level {a['level']}"].append(a)
        groups[f"{a['option']} {'held-out colour' if a['held_out'] else 'training colours'}"].append(a)
    pairs: dict[str, list] = defaultdict(list)
    for a in attempts:
        pairs[f"{a['option']} {a['pair']}"].append(a)
    solved = sum(r["success"] for r in results)
    print(f"{solved}/{len(results)} worlds solved and verified; {len(attempts)} proposals tried, "
          f"{sum(not a['ok'] for a in attempts)} rejected")
    width = max([len(k) for k in kinds] + [6])
    head = f"{'group':34s} {'tried':>6s} {'ok%':>5s} " + " ".join(f"{k:>{width}s}" for k in kinds)
    print(head)

    def row(name: str, rows: list) -> None:
        c = Counter(a["kind"] for a in rows if not a["ok"])
        n = len(rows)
        print(f"{name[:34]:34s} {n:6d} {100 * sum(a['ok'] for a in rows) / n:5.1f} "
              + " ".join(f"{100 * c[k] / n:{width - 1}.1f}%" for k in kinds))

    for name in sorted(groups, key=lambda g: (g != "all", g)):
        row(name, groups[name])
    print("colour pairs with the most rejected proposals:")
    worst = sorted(pairs.items(), key=lambda kv: -sum(not a["ok"] for a in kv[1]))[:12]
    for name, rows in worst:
        row("  " + name, rows)
    failed = [r for r in results if not r["success"]]
    stops = Counter(("cap" if "wall-clock" in r["reason"] else "budget" if "within" in r["reason"] else
                     "exhausted" if "every option" in r["reason"] else "execution") for r in failed)
    print("failed worlds by how they ended: " + ", ".join(f"{k} {v}" for k, v in stops.most_common()))


def table_main(args) -> int:
    from solve import parse_seeds, run_fresh

    seeds = parse_seeds(args.seeds)
    jobs = [(args.problem, args.split, s, args.sampler, args.weights if args.sampler == "learned" else None,
             args.verify) for s in seeds]
    results = run_fresh(table_job, jobs, args.workers, "worlds")
    if args.json_out:
        with open(args.json_out, "w") as f:
            for r in results:
                f.write(json.dumps(r) + "\n")
    print(f"{args.problem}{f' ({args.split} split)' if args.split else ''}, sampler {args.sampler}"
          f"{f' ({args.weights})' if args.sampler == 'learned' else ''}, seeds {args.seeds}, verify {args.verify}:")
    print_table(results)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="problems/stack_obstacle.yaml")
    ap.add_argument("--split", default=None, help="train or test worlds of a problem file that has splits")
    ap.add_argument("--seeds", default="100000:100010")
    ap.add_argument("--weights", default=str(WEIGHTS))
    ap.add_argument("--k", type=int, default=8)
    ap.add_argument("--table", action="store_true", help="solve each world and count why proposals were rejected")
    ap.add_argument("--sampler", default="learned", help="--table: the sampler (learned, geometric, ...)")
    ap.add_argument("--verify", default="kinematic", choices=("kinematic", "physics"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json-out", default=None, help="--table: each world's outcome and attempts as JSON lines")
    args = ap.parse_args(argv)
    if args.table:
        return table_main(args)
    lo, hi = map(int, args.seeds.split(":"))
    sampler = LearnedGoalSampler.load(args.weights)
    rows = []  # (top xy cm, top yaw deg, best xy cm, best-on-grasp, block yaw rad, top-on-grasp)
    held = []  # whether each row's block has a held-out colour
    for seed in tqdm(range(lo, hi), desc="worlds"):
        problem = load_problem(args.problem, seed=seed, **({"split": args.split} if args.split else {}))
        sampler.check_problem(problem)  # a prompted model learns the world's colours and goal here
        world = World(problem)
        state = world.initial_state()
        held_out = held_out_colours(problem.source)
        obs = sampler_observation(world, state)
        for block in problem.block_names:
            X = state.object_poses[block]
            props = sampler.propose(obs, Action("pick", block), args.k)
            xy = [100 * np.linalg.norm(p.pose[:2, 3] - X[:2, 3]) for p in props]
            yaw = [face_yaw_error_deg(yaw_of(p.pose), yaw_of(X)) for p in props]
            on = [a <= POS_CM and b <= YAW_DEG for a, b in zip(xy, yaw)]
            rows.append((xy[0], yaw[0], min(xy), any(on), yaw_of(X), on[0]))
            held.append(block.split("_")[0] in held_out)
    top, top_yaw, best, best_on, block_yaw, top_on = (np.array(c, float) for c in zip(*rows))
    tol = physics.GRASP_TOL_X * 100
    print(f"{len(top)} blocks on {hi - lo} worlds of {args.problem}{f' ({args.split} split)' if args.split else ''}, "
          f"pick proposals vs the true block:")
    print(f"  top-ranked: xy median {np.median(top):.2f} cm, p90 {np.percentile(top, 90):.2f} cm, "
          f"within {tol:.1f} cm {np.mean(top <= tol):.0%}; yaw error median {np.median(top_yaw):.1f} deg, "
          f"p90 {np.percentile(top_yaw, 90):.1f} deg; within {POS_CM} cm and {YAW_DEG:.0f} deg {np.mean(top_on):.0%}")
    print(f"  best of {args.k}: xy median {np.median(best):.2f} cm, within {POS_CM} cm and {YAW_DEG:.0f} deg "
          f"(some proposal) {np.mean(best_on):.0%}")
    held = np.array(held, bool)
    if held.any() and (~held).any():
        print(f"  top-ranked on a grasp: held-out colours {np.mean(top_on[held]):.0%} ({held.sum()} blocks), "
              f"training colours {np.mean(top_on[~held]):.0%} ({(~held).sum()})")
    folded = np.abs((block_yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4)
    small = folded <= np.radians(6)
    if small.any() and (~small).any():
        print(f"  top-ranked on a grasp: blocks turned <= 6 deg from a face {np.mean(top_on[small]):.0%} "
              f"({small.sum()}), turned more {np.mean(top_on[~small]):.0%} ({(~small).sum()})")
    return 0


if __name__ == "__main__":
    run_main(main)
