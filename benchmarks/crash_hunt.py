"""The crash hunt: every shipped problem and generated user scenes through the command line, with every sampler,
search and --execute mode, counting internal errors (exit 3: a traceback a user would have seen).

    python benchmarks/crash_hunt.py [--scenes 200] [--iterations 8] [--out results/crash_hunt.jsonl]

Scenes come from `tamp.domains.stack.scene_generator.user_scene` (seeds 0..N-1, half of them of its held-out
split): one table or one to three surfaces, 2-6 blocks of any colour and yaw, blockers, boxes, start stacks, and
every goal kind. Scene i runs with the i-th combination of sampler x search x execute mode (cycling, so each
combination runs about N / 48 times); every tenth run verifies in physics. Each run is `tamp.solve.main` in
this process under `tamp.cli.run_main`'s rules: exit 0/1 (planned or not), 2 (refused input, one line) or 3
(an internal error). Prints one line per run that ended in 3, then the counts by exit code; exit 1 when any run
ended in 3.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path

import yaml

from tamp.cli import EXIT_BAD_INPUT, EXIT_INTERNAL, UserError
from tamp.domains.stack.scene_generator import user_scene
from tamp.fileio import WriteError
from tamp.problem import ProblemError, shipped_problems

SAMPLERS = ("learned", "geometric", "heuristic", "uniform")
SEARCHES = ("auto", "mcts", "greedy", "pddl")
EXECUTE = (None, "open-loop", "closed-loop")
COMBINATIONS = tuple(itertools.product(SAMPLERS, SEARCHES, EXECUTE))


def run(argv: list[str]) -> tuple[int, str]:
    """`python -m tamp.solve ARGV` in this process: (exit code, the error line for codes 2 and 3)."""
    import importlib

    cli = importlib.import_module("tamp.solve")  # the command line module (tamp/solve.py), not the function

    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            return int(cli.main(argv)), ""
    except (ProblemError, UserError, WriteError) as e:
        return EXIT_BAD_INPUT, " ".join(str(e).split())[:300]
    except SystemExit as e:  # argparse
        return int(e.code or 0), err.getvalue().strip().splitlines()[-1:][0] if err.getvalue().strip() else ""
    except Exception as e:  # noqa: BLE001 - what this hunt counts
        import traceback

        where = traceback.extract_tb(e.__traceback__)[-1]
        return EXIT_INTERNAL, f"{type(e).__name__}: {' '.join(str(e).split())[:200]} ({where.filename}:{where.lineno})"


def cases(n_scenes: int, iterations: int, folder: Path) -> list[tuple[str, list[str]]]:
    """(name, argv) of every run: the shipped problems with each sampler, then the generated scenes."""
    common = ["-q", "--iterations", str(iterations), "--time-limit", "120"]
    out = []
    for name in shipped_problems():
        for sampler in SAMPLERS:
            out.append((f"{name}/{sampler}", [name, "--sampler", sampler, "--verify", "kinematic", *common]))
    for i in range(n_scenes):
        split = "train" if i % 2 == 0 else "test"
        path = folder / f"scene_{i}.yaml"
        path.write_text(yaml.safe_dump(user_scene(i, split), sort_keys=False))
        sampler, search, execute = COMBINATIONS[i % len(COMBINATIONS)]
        argv = [str(path), "--sampler", sampler, "--search", search,
                "--verify", "physics" if i % 10 == 9 else "kinematic", *common]
        if execute:
            argv += ["--execute", execute]
        out.append((f"scene {i} ({split}) {sampler}/{search}/{execute or 'plan'}", argv))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=200, help="generated user scenes (default 200)")
    ap.add_argument("--iterations", type=int, default=8, help="search iterations per run (default 8)")
    ap.add_argument("--only-scenes", action="store_true", help="skip the shipped problems")
    ap.add_argument("--out", type=Path, default=None, help="write one JSON row per run here")
    args = ap.parse_args(argv)
    from tqdm import tqdm

    counts: dict[int, int] = {}
    crashes = []
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        todo = cases(args.scenes, args.iterations, Path(tmp))
        if args.only_scenes:
            todo = [c for c in todo if c[0].startswith("scene")]
        for name, cmd in tqdm(todo, desc="runs", file=sys.stderr):
            t0 = time.perf_counter()
            code, line = run(cmd)
            counts[code] = counts.get(code, 0) + 1
            rows.append({"run": name, "exit": code, "error": line, "wall_s": round(time.perf_counter() - t0, 2)})
            if code == EXIT_INTERNAL:
                crashes.append(f"{name}: {line}")
                tqdm.write(f"internal error: {name}: {line}", file=sys.stderr)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("".join(json.dumps(r) + "\n" for r in rows))
    for c in crashes:
        print(f"CRASH {c}")
    names = {0: "planned and verified", 1: "no plan / failed", 2: "refused (one line)", 3: "internal error"}
    print(f"{len(rows)} runs: " + ", ".join(f"{counts.get(k, 0)} {v}" for k, v in names.items())
          + "".join(f", {n} exit {k}" for k, n in sorted(counts.items()) if k not in names))
    return 1 if crashes else 0


if __name__ == "__main__":
    sys.exit(main())
