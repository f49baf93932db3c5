"""How much of drake-tamp's blocks worlds the learned sampler's camera sees: what stands in the way of the
learned sampler there, measured.

Run: python benchmarks/camera_coverage.py --problems DIR [--split test]
DIR as for benchmarks/blocksworld.py (their data_generation folder, or one set's folder). For every problem the
importer's camera (the one the learned model reads, 64 x 64) projects each object's start centre: printed per
set, the share of objects whose centre falls inside the image, and how many pixels a block's 4.5 cm edge spans
there. Then what one camera looking straight down over every table of a problem would give: the side of the
square it must cover (the tables' corners, furthest from the robot's base) and a block edge in pixels at 64
pixels across it.
"""
from __future__ import annotations

import argparse
import collections
import statistics
import sys

import numpy as np


BLOCK_EDGE_M = 0.045


def coverage(problem) -> tuple[int, int, list[float], float]:
    """(objects, objects whose centre the camera's image holds, block edge in pixels of each seen, the side of
    the square around the base that holds every table's top)."""
    from tamp.domains.stack.footprints import box_corners
    from tamp.scene import project_to_image

    cam = problem.camera
    seen, edges = 0, []
    for block in problem.blocks:
        centre = np.asarray(block.position, float)
        (u, v), (u1, v1) = project_to_image(cam, np.array([centre, centre + [BLOCK_EDGE_M, 0, 0]]))
        if 0 <= u < cam.width and 0 <= v < cam.height:
            seen += 1
            edges.append(float(np.hypot(u1 - u, v1 - v)))
    corners = (np.concatenate([box_corners(s.center_xy, s.yaw, s.size[:2]) for s in problem.surfaces])
               if problem.surfaces else np.zeros((1, 2)))
    side = 2 * float(np.abs(corners).max())
    return len(problem.blocks), seen, edges, side


def main(argv: list[str] | None = None) -> int:
    from blocksworld import BenchmarkError, problem_sets
    from tamp.problem import ProblemError, load_problem

    ap = argparse.ArgumentParser(prog="python benchmarks/camera_coverage.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", required=True, metavar="DIR", help="their data_generation folder, or one set's")
    ap.add_argument("--split", choices=("train", "test"), default="test")
    args = ap.parse_args(argv)
    try:
        sets = problem_sets(args.problems, args.split)
    except BenchmarkError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    totals = collections.Counter()
    print("| set | problems | objects | centre inside the 64 x 64 image | block edge there, median px | "
          "one camera over all tables: square side, median m | block edge there, px |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, files in sets.items():
        objects = seen = 0
        edges, sides = [], []
        for path in files:
            try:
                problem = load_problem(path, seed=0)
            except ProblemError as err:
                print(f"error: {err}", file=sys.stderr)
                return 2
            n, s, e, side = coverage(problem)
            objects, seen, edges, sides = objects + n, seen + s, edges + e, sides + [side]
            width = problem.camera.width
        side = statistics.median(sides)
        edge = f"{statistics.median(edges):.1f}" if edges else "-"
        print(f"| {name} | {len(files)} | {objects} | {seen} ({100 * seen / max(1, objects):.1f}%) | {edge} | "
              f"{side:.2f} | {width * BLOCK_EDGE_M / side:.1f} |")
        totals.update(objects=objects, seen=seen)
    print(f"all sets: {totals['seen']} of {totals['objects']} object centres inside the image "
          f"({100 * totals['seen'] / max(1, totals['objects']):.1f}%)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
