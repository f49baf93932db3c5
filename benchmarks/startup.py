"""How long a user waits: `python -m tamp.solve problems/stack_obstacle.yaml` to a verified plan, and the import.

    python benchmarks/startup.py [--repeats 5] [--problem problems/stack_obstacle.yaml]

Runs, interleaved `--repeats` times: the command with physics verification (the default), with
`--verify kinematic`, and `python -c "import tamp.solve"`; prints the median and range of each wall time (a
fresh process each, as a user's command is). The figures depend on the machine's load: quote them with it.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def wall(cmd: list[str]) -> float:
    """One run's wall time (s); a failed run is an error."""
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()[-300:]}")
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--problem", default="problems/stack_obstacle.yaml")
    args = ap.parse_args(argv)
    py = [sys.executable]
    runs = {"solve, physics check": py + ["-m", "tamp.solve", args.problem, "-q"],
            "solve, kinematic check": py + ["-m", "tamp.solve", args.problem, "-q", "--verify", "kinematic"],
            "import tamp.solve": py + ["-c", "import tamp.solve"]}
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(args.repeats):
        for name, cmd in runs.items():
            times[name].append(wall(cmd))
    for name, ts in times.items():
        print(f"{name:<24} median {statistics.median(ts):6.2f} s  (range {min(ts):.2f}-{max(ts):.2f} s, "
              f"{len(ts)} runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
