"""Solve drake-tamp's blocks worlds (rvl-lab-utoronto/drake-tamp, RA-L 2023) and print our table beside theirs.

Run: python benchmarks/blocksworld.py --problems DIR [--samplers geometric,learned] [--search mcts,pddl]
     [--time-limit 90] [--limit N] [--split test] [--seed 0] [--rows ROWS.jsonl [--report [--rerun RERUN.jsonl]]]
     [--shard K/N | --ray [ADDRESS]]
     [--json OUT.json]

DIR is their ``experiments/blocks_world/data_generation`` folder (every set in it: each SET/SPLIT/*.yaml,
``--split`` choosing the split, test by default) or one folder of problem files (``stacking/test``: the set
is named after it). Each file is read by tamp.problem.load_problem (the drake-tamp importer,
tamp/domains/stack/drake_tamp.py), planned with each sampler and search under the time limit (our search's
iteration budget is lifted so that the clock decides, as it did for them), and every plan found is executed
and verified in physics (tamp.solver.solve with verify="physics"): solved means verified, and planned within the
time limit (the search checks its clock between refinements, so a plan may come a little late: that counts as
unsolved). Per set, sampler
and search: solved of N, mean and median planning time of the solved, median motion calls of the solved,
solved per goal-stack height; problems with an object the arm cannot take from above (the importer's
`unreachable`; the arm is their Panda at its base, or ours with ``--robot ur5``) are counted apart, named, and not
in N. A file that fails to
load is counted apart too, with its one-line reason.

The problems run in an order that spreads over the sets and over each set's sizes (the first problem of
every set, then their last ones, then the middles...), so a run stopped early still spans every set. With
``--rows``, each problem's row is appended to that file as soon as it is done, and a later run with the same
file plans only what it does not hold yet: the six test sets (hours on two cores) can be run across sessions;
``--report`` prints the table of what the file holds and plans nothing; ``--rerun FILE`` (repeatable) counts each
unsolved row by its row in a file of second tries (the failures planned again on newer code), a later file
winning. ``--shard K/N`` plans only the K-th of
every N problems (by their place in the run order, so a resumed shard takes the same ones): N processes with
the same ``--rows`` file share a machine's cores (each appends whole lines), each problem still on one core.
``--ray`` plans the problems as Ray tasks instead (a local Ray instance; ``--ray HEAD:6379`` a cluster started
with ``ray start``, this package installed on every machine), the rows written as they come back: the same rows
as one process, in the order they finish (docs/blocksworld.md).

Their numbers (the paper's table, 100 test problems per set, 90 s) ran on other hardware with another
arm: compare counts within the time limit, and times only as an order of magnitude.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path


# The paper's results, 100 test problems per set, 90 s: set -> planner -> (solved, mean time of the solved, s).
PUBLISHED: dict[str, dict[str, tuple[int, float]]] = {
    "stacking": {"ADAPTIVE": (47, 16.95), "INFORMED": (54, 7.94), "PLOI": (47, 9.20)},
    "clutter": {"ADAPTIVE": (54, 30.99), "INFORMED": (54, 12.15), "PLOI": (49, 16.11)},
    "non_monotonic": {"ADAPTIVE": (27, 31.45), "INFORMED": (58, 33.88), "PLOI": (25, 29.71)},
    "distractors": {"ADAPTIVE": (77, 47.82), "INFORMED": (100, 9.65), "PLOI": (100, 6.62)},
}
PUBLISHED_N = 100
SPLIT_NAMES = ("train", "test")


class BenchmarkError(Exception):
    """Bad input (a folder): printed as one line, exit 2."""


def problem_sets(folder: str | Path, split: str = "test") -> dict[str, list[Path]]:
    """{set name: its problem files, sorted} under `folder`: one set's folder (``stacking``: its `split`
    folder's files), or a folder of sets (their data_generation: each SET/`split`/*.yaml, or SET/*.yaml; the
    loose files beside the sets are left out), or one folder of files (``stacking/test``, named after the set
    when the folder is a split)."""
    root = Path(folder)
    if not root.exists():
        raise BenchmarkError(f"--problems {folder}: no such folder")
    if not root.is_dir():
        raise BenchmarkError(f"--problems {folder}: not a folder (give the folder of the problem files)")
    def files(d: Path) -> list[Path]:
        return sorted(p for p in d.glob("*.yaml") if p.is_file())

    if files(root / split):
        return {root.resolve().name: files(root / split)}
    sets = {}
    for sub in sorted(p for p in root.iterdir() if p.is_dir()):
        found = files(sub / split) or files(sub)
        if found:
            sets[sub.name] = found
    if not sets and files(root):
        name = root.resolve().parent.name if root.resolve().name in SPLIT_NAMES else root.resolve().name
        return {name: files(root)}
    if not sets:
        raise BenchmarkError(f"--problems {folder}: no problem files (*.yaml in it, in SET/{split}/ or in SET/)")
    return sets


def summarize(rows: list[dict]) -> list[dict]:
    """One summary per (set, sampler, search) of the per-problem rows (`run_one`'s), in first-seen order."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["set"], r["sampler"], r["search"]), []).append(r)
    out = []
    for (name, sampler, search), rs in groups.items():
        unreachable = [r for r in rs if r.get("unreachable")]
        failed_load = [r for r in rs if r.get("error") and not r.get("unreachable")]
        counted = [r for r in rs if not r.get("unreachable") and not r.get("error")]
        solved = [r for r in counted if r["solved"]]
        times = [r["time_s"] for r in solved]
        heights: dict[int, list[int]] = {}
        for r in counted:
            h = heights.setdefault(int(r["goal_stack"]), [0, 0])
            h[0] += bool(r["solved"])
            h[1] += 1
        out.append({
            "set": name, "sampler": sampler, "search": search, "n": len(counted), "solved": len(solved),
            "mean_time_s": statistics.fmean(times) if times else None,
            "median_time_s": statistics.median(times) if times else None,
            "median_motion_calls": statistics.median([r["motion_calls"] for r in solved]) if solved else None,
            "by_goal_stack": {h: tuple(v) for h, v in sorted(heights.items())},
            "unreachable": [r["file"] for r in unreachable],
            "unreachable_solved": sum(bool(r["solved"]) for r in unreachable),
            "not_loaded": [(r["file"], r["error"]) for r in failed_load],
        })
    return out


def _num(value, fmt: str = ".2f") -> str:
    return "-" if value is None else format(value, fmt)


def format_table(summaries: list[dict], time_limit: float) -> str:
    """Our rows (markdown) beside the published ones of the same set, then what was counted apart."""
    lines = [f"| set | planner | solved | mean s | median s | median motion calls | solved by goal-stack height |",
             "|---|---|---|---|---|---|---|"]
    sets = list(dict.fromkeys(s["set"] for s in summaries))
    for name in sets:
        for s in (s for s in summaries if s["set"] == name):
            heights = ", ".join(f"{h}: {a}/{b}" for h, (a, b) in s["by_goal_stack"].items()) or "-"
            run = s["n"] + len(s["unreachable"]) + len(s["not_loaded"])
            part = f" ({run} of {s['in_set']} run)" if s.get("in_set", run) > run else ""
            lines.append(f"| {name} | ours: {s['sampler']} + {s['search']} | {s['solved']}/{s['n']}{part} | "
                         f"{_num(s['mean_time_s'])} | {_num(s['median_time_s'])} | "
                         f"{_num(s['median_motion_calls'], 'g')} | {heights} |")
        for planner, (solved, mean) in PUBLISHED.get(name, {}).items():
            lines.append(f"| {name} | theirs: {planner} | {solved}/{PUBLISHED_N} | {mean:.2f} | - | - | - |")
    lines.append("")
    lines.append(f"Ours: {time_limit:g} s per problem, verified in physics, this machine. Theirs: the paper's "
                 f"table ({PUBLISHED_N} test problems per set, 90 s, a Panda, other hardware): compare the counts "
                 "within the time limit, and the times only as an order of magnitude.")
    for s in summaries:
        who = f"{s['set']} ({s['sampler']} + {s['search']})"
        if s["unreachable"]:
            lines.append(f"{who}: {len(s['unreachable'])} with an object the arm cannot reach, not counted "
                         f"(solved anyway: {s['unreachable_solved']}): {', '.join(s['unreachable'])}")
        for file, error in s["not_loaded"]:
            lines.append(f"{who}: not loaded: {file}: {error}")
    return "\n".join(lines)


def evenly_spaced(items: list, n: int) -> list:
    """n of the items at even strides, first and last included (all of them when there are no more than n): a
    subset that spans the set's sizes, since the file names sort by block count."""
    if len(items) <= n:
        return list(items)
    if n == 1:
        return [items[0]]
    return [items[round(i * (len(items) - 1) / (n - 1))] for i in range(n)]


def spread(items: list) -> list:
    """The items reordered so that every prefix is spread over the whole list: the ends first, then the
    middle, then the quarters and so on (`evenly_spaced` at 2, 3, 5, 9... points), the rest in order."""
    order, seen, n = [], set(), 2
    while len(order) < len(items) and n <= 2 * len(items):
        for item in evenly_spaced(list(range(len(items))), n):
            if item not in seen:
                seen.add(item)
                order.append(item)
        n = 2 * n - 1
    order += [i for i in range(len(items)) if i not in seen]
    return [items[i] for i in order]


def interleave(sets: dict[str, list]) -> list[tuple[str, object]]:
    """(set, item) pairs taking one from each set in turn, each set in `spread` order."""
    queues = {name: spread(items) for name, items in sets.items()}
    out = []
    for i in range(max((len(q) for q in queues.values()), default=0)):
        out += [(name, q[i]) for name, q in queues.items() if i < len(q)]
    return out


def job_key(set_name: str, file: str, sampler: str, search: str, seed, time_limit) -> tuple:
    """What makes two runs the same job: the problem, the planner and the settings it ran under."""
    return (set_name, file, sampler, search, seed, time_limit)


def row_key(row: dict) -> tuple:
    """A row's `job_key`."""
    return job_key(row["set"], row["file"], row["sampler"], row["search"], row.get("seed"), row.get("time_limit_s"))


def read_rows(path: Path) -> list[dict]:
    """The rows a previous run appended to `path` (none when it does not exist). A last line cut off mid-write
    (the run was killed) is dropped: that problem is planned again; any other bad line is an error."""
    if not path.exists():
        return []
    lines = path.read_text().splitlines()
    rows = []
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
            row_key(row)
        except (json.JSONDecodeError, KeyError, TypeError) as err:
            if number == len(lines):
                break
            raise BenchmarkError(f"--rows {path}: line {number} is not a row of this benchmark ({err})") from None
        rows.append(row)
    return rows


def with_reruns(rows: list[dict], reruns: list[list[dict]]) -> tuple[list[dict], int]:
    """`rows` with each unsolved row replaced by the same job's row in `reruns` (files of second tries, later
    ones winning), and how many were replaced. A solved row stays as it ran."""
    latest = {row_key(r): r for rerun in reruns for r in rerun}
    out = [latest.get(row_key(r), r) if not r["solved"] else r for r in rows]
    return out, sum(a is not b for a, b in zip(rows, out))


def run_one(path: Path, set_name: str, sampler: str, search: str, time_limit: float, seed: int,
            robot: str | None = None) -> dict:
    """Load, plan and verify one problem file with its arm (their Panda; `robot`: ours in its place): its row."""
    from tamp.problem import ProblemError, load_problem
    from tamp.yaml_read import read_yaml
    from tamp.cli import UserError
    import tamp.solver

    row = {"set": set_name, "sampler": sampler, "search": search, "file": path.name, "seed": seed,
           "time_limit_s": time_limit, "solved": False, "time_s": None, "motion_calls": None, "goal_stack": 0, "unreachable": [], "error": ""}
    try:
        row.update(imported_fields(read_yaml(path), path, robot))
        problem = load_problem(path, seed=seed, robot=robot)
        row["robot"] = getattr(problem, "robot", None)
    except ProblemError as err:
        row["error"] = " ".join(str(err).split())
        return row
    try:  # a sampler by name, as the CLI's (the learned one falls back to the prompted model where it can)
        world = tamp.solver.domain_of(problem).make_world(problem)
        result = tamp.solver.solve(problem, sampler, seed=seed, plan_time_limit_s=time_limit, max_iterations=10**9,
                                   search=search, verify="kinematic", world=world)
    except UserError as err:  # the sampler refused the problem: it counts as failing on it
        row["reason"] = " ".join(str(err).split())
        return row
    late = result.success and result.stats.plan_time_s > time_limit  # the last refinement ran past the limit
    success, reason = bool(result.success), result.reason
    if success and not late:  # physics only for a plan that counts (a late one is unsolved whatever it does)
        success, reason, _, _ = tamp.solver.verify_plan(problem, world, world.initial_state(), result.plan, "physics")
    row.update(solved=success and not late, time_s=result.stats.plan_time_s,
               motion_calls=result.stats.motion_calls,
               reason=(f"planned, but in {result.stats.plan_time_s:.1f} s: past the {time_limit:g} s limit"
                       if late else reason))
    return row


def planned(todo: list[tuple], args: argparse.Namespace):
    """Each job's row, in this process one after another, or (`--ray`) as Ray tasks as they finish."""
    tasks = [(f, name, sampler, search, args.time_limit, args.seed, args.robot) for name, f, sampler, search in todo]
    if args.ray is None:
        return (run_one(*task) for task in tasks)
    from tamp.parallel import ray_results

    return ray_results(run_one, tasks, args.ray or None)


def recounted(sets: dict[str, list[Path]], row: dict) -> dict:
    """`recount` of a row by its file in the sets given to this run (a row of a file outside them: as it is)."""
    path = next((f for f in sets.get(row["set"], []) if f.name == row["file"]), None)
    return row if path is None else recount(row, path)


def imported_fields(data, path: Path, robot: str | None = None) -> dict:
    """What the importer derives from a drake-tamp file alone: its `goal_stack` and what is `unreachable`
    ({} for a file of ours). ProblemError for a malformed one."""
    from tamp.domains.stack.drake_tamp import import_data, is_drake_tamp

    if not is_drake_tamp(data):
        return {}
    imported = import_data(data, path, robot)
    return {"goal_stack": imported.goal_stack, "unreachable": [list(u) for u in imported.unreachable]}


def recount(row: dict, path: Path) -> dict:
    """The row with `imported_fields` derived again for its arm, so that a report counts every row by the current
    import rule, whenever it was planned (a row without an arm was planned with the UR5, the only arm then)."""
    from tamp.problem import ProblemError
    from tamp.robot import DEFAULT_ARM
    from tamp.yaml_read import read_yaml

    try:
        return {**row, **imported_fields(read_yaml(path), path, row.get("robot") or DEFAULT_ARM)}
    except ProblemError:
        return row


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="python benchmarks/blocksworld.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", required=True, metavar="DIR",
                    help="their data_generation folder, or one folder of problem files (e.g. stacking/test)")
    ap.add_argument("--samplers", default="geometric", help="comma-separated samplers (default geometric)")
    ap.add_argument("--search", default="mcts", help="comma-separated searches: mcts, greedy, pddl (default mcts)")
    ap.add_argument("--time-limit", type=float, default=90.0, help="seconds per problem (default 90, as theirs)")
    ap.add_argument("--limit", type=int, default=None, metavar="N",
                    help="N problems of each set, evenly spaced in name order (their names lead with the block count)")
    ap.add_argument("--split", choices=SPLIT_NAMES, default="test", help="which split of each set (default test)")
    ap.add_argument("--seed", type=int, default=0, help="seed of every search (default 0)")
    ap.add_argument("--robot", default=None, help="plan with this arm of ours in place of theirs (ur5); default their "
                    "Panda at its X_WB (docs/robots.md)")
    ap.add_argument("--rows", type=Path, metavar="ROWS.jsonl",
                    help="append each problem's row here as it is done; problems already in it are not run again")
    ap.add_argument("--report", action="store_true",
                    help="plan nothing: print the table of the problems already in --rows (a run still going on), "
                         "each counted by the current import rule (what its file holds out of its arm's reach)")
    ap.add_argument("--rerun", type=Path, action="append", default=[], metavar="RERUN.jsonl",
                    help="with --report: count each unsolved row of --rows by its row in this file of second tries "
                         "(repeatable, a later file winning), e.g. the failures re-run on newer code")
    ap.add_argument("--shard", type=parse_shard, default=(1, 1), metavar="K/N",
                    help="plan only the K-th of every N problems (default 1/1: all); run N processes on one --rows")
    ap.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                    help="plan the problems as Ray tasks: a local Ray instance, or the cluster at ADDRESS "
                         "(HEAD:6379); the same rows as one process or shards")
    ap.add_argument("--json", type=Path, metavar="OUT", help="write the rows and the summaries as JSON")
    return ap.parse_args(argv)


def parse_shard(text: str) -> tuple[int, int]:
    """'K/N' (1 <= K <= N) as (K, N); anything else is argparse's one-line error."""
    try:
        k, n = (int(part) for part in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected K/N such as 1/2, got {text!r}") from None
    if not 1 <= k <= n:
        raise argparse.ArgumentTypeError(f"expected 1 <= K <= N, got {text!r}")
    return k, n


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    args = parse_args(argv)
    sets = problem_sets(args.problems, args.split)
    if args.limit is not None:
        if args.limit < 1:
            raise BenchmarkError(f"--limit: expected a whole number >= 1, got {args.limit}")
        sets = {k: evenly_spaced(v, args.limit) for k, v in sets.items()}
    if not args.time_limit > 0:
        raise BenchmarkError(f"--time-limit: expected a positive number of seconds, got {args.time_limit}")
    samplers = [s for s in args.samplers.split(",") if s]
    searches = [s for s in args.search.split(",") if s]
    jobs = [(name, f, sampler, search) for name, f in interleave(sets) for sampler in samplers for search in searches]
    done = {}
    if args.rows:
        kept = read_rows(args.rows)
        done = {row_key(r): r for r in kept}
        if args.rows.exists() and not args.rows.read_text().endswith("\n"):  # drop a line cut by a kill
            args.rows.write_text("".join(json.dumps(r, default=str) + "\n" for r in kept))
    if args.report and not args.rows:
        raise BenchmarkError("--report: give the --rows file to report on")
    if args.rerun and not args.report:
        raise BenchmarkError("--rerun: only with --report (it changes what is counted, not what is planned)")
    for path in args.rerun:
        if not path.is_file():
            raise BenchmarkError(f"--rerun {path}: no such file")
    reruns = [read_rows(path) for path in args.rerun]
    rows, todo = [], []
    shard, shards = args.shard
    for index, (name, f, sampler, search) in enumerate(jobs):
        key = job_key(name, f.name, sampler, search, args.seed, args.time_limit)
        if key in done:
            rows.append(recount(done[key], f) if args.report else done[key])
        elif not args.report and index % shards == shard - 1:
            todo.append((name, f, sampler, search))
    if rows:
        print(f"{len(rows)} of {len(jobs)} problems already in {args.rows}: not run again")
    if reruns:
        rows, replaced = with_reruns(rows, [[recounted(sets, r) for r in rerun] for rerun in reruns])
        print(f"{replaced} unsolved rows counted by their re-run in {', '.join(map(str, args.rerun))}")
    bar = tqdm(total=len(todo), desc="blocksworld", unit="problem", disable=not todo)  # a report plans nothing
    for row in planned(todo, args):
        bar.update(1)
        bar.set_postfix_str(f"{row['set']}/{row['file']} {row['sampler']}+{row['search']}")
        rows.append(row)
        if args.rows:
            with args.rows.open("a") as out:
                out.write(json.dumps(row, default=str) + "\n")
    bar.close()
    summaries = summarize(rows)
    for s in summaries:
        s["in_set"] = len(sets[s["set"]])
    print(format_table(summaries, args.time_limit))
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "summaries": summaries, "published": PUBLISHED,
                                         "time_limit_s": args.time_limit}, indent=1, default=str))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BenchmarkError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
