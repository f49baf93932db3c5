"""How far a carried block strays in physics from where the kinematic plan carries it.

Run: python benchmarks/held_track.py PROBLEM.yaml [PROBLEM.yaml ...] [--seed 0] [--search pddl]
Each problem (ours or a drake-tamp file) is planned with the geometric sampler (kinematic verification, 90 s),
then simulated in Drake (`tamp.domains.stack.sim.simulate`). After every simulator step of a step that holds a
block, the block's corners are compared with where the plan puts them (fk of the planned joints at that time,
times the planned grasp), split into the arm's tracking (fk of the simulated joints, the planned grasp) and the
block's pivot in the grasp (the simulated block against that). Printed per problem and sub-action: the largest
corner deviation of each kind (mm), the largest contact force the monitors saw there, and the verdict. The
planner keeps a carried block `execute.HELD_OBSTACLE_GAP` (1 mm) clear of everything: what strays farther than
that near a blocker touches it.
"""
from __future__ import annotations

import argparse

import numpy as np
from solve import geometric_plan  # benchmarks/solve.py (this script's folder is on sys.path)

from tamp.robot import robot_description
from tamp.cli import run_main
from tamp.domains.stack import sim
from tamp.domains.stack.sim_build import timeline


def _corners(half: np.ndarray) -> np.ndarray:
    """(4, 8) the box's corners in its own frame, homogeneous."""
    return np.array([[sx * half[0], sy * half[1], sz * half[2], 1.0]
                     for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]).T


def measure(path: str, seed: int = 0, search: str = "pddl") -> dict | None:
    """{'verdict': (success, reason), 'steps': {label: [total, tracking, pivot (m), force (N), other]}}; None when
    the geometric sampler finds no plan."""
    problem, world, result = geometric_plan(path, seed, search)
    if not result.success:
        return None
    plan = result.plan
    arm, _, windows, _ = timeline(plan, np.asarray(problem.start_q, float), float(problem.start_gripper), {},
                                   robot_description(problem.robot).gripper.max_opening)
    steps: dict[str, list] = {}
    contacts = sim._Run.contacts

    def watched(run, held, busy, may_touch=frozenset(), pairs=None):
        out = contacts(run, held, busy, may_touch, pairs)
        step = next((s for a, b, s in windows if a - 1e-9 <= run.t <= b + 1e-9), None)
        if held is not None and step is not None and step.start_state is not None and step.start_state.held == held:
            grasp = np.asarray(step.start_state.grasp)
            corners = _corners(np.asarray(problem.block(held).dims) / 2)
            planned = world.fk(arm.value(run.t).ravel()) @ grasp
            tracked = world.fk(run.joint_state()[0]) @ grasp
            actual = run.read()[1][held]
            apart = lambda A, B: float(np.linalg.norm((A @ corners - B @ corners)[:3], axis=0).max())  # noqa: E731
            row = steps.setdefault(step.label, [0.0, 0.0, 0.0, 0.0, ""])
            for i, d in enumerate((apart(actual, planned), apart(tracked, planned), apart(actual, tracked))):
                row[i] = max(row[i], d)
            if out[0] > row[3]:
                row[3], row[4] = out[0], out[2]
        return out

    sim._Run.contacts = watched
    try:
        res = sim.simulate(problem, plan, record=False)
    finally:
        sim._Run.contacts = contacts
    return {"verdict": (res.success, res.reason), "steps": steps}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems", nargs="+")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--search", default="pddl", help="mcts, greedy or pddl (default pddl)")
    args = ap.parse_args(argv)
    for path in args.problems:
        row = measure(path, args.seed, args.search)
        if row is None:
            print(f"{path}: no plan")
            continue
        ok, reason = row["verdict"]
        print(f"{path}: physics {'passed' if ok else 'failed: ' + reason}")
        print(f"  {'sub-action':<44} {'total mm':>8} {'tracking':>8} {'pivot':>6} {'contact N':>9}")
        for label, (total, track, pivot, force, other) in row["steps"].items():
            print(f"  {label:<44} {1000 * total:8.1f} {1000 * track:8.1f} {1000 * pivot:6.1f} {force:9.1f} {other}")
    return 0


if __name__ == "__main__":
    run_main(main)
