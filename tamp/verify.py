"""Replay a saved plan on a scene or problem file and verify it (in physics by default).

    python -m tamp.verify SCENE_OR_PROBLEM.yaml PLAN.json [--seed N] [--verify physics|kinematic]
        [--json OUT.json] [--html OUT.html]

PLAN.json is what `python -m tamp.solve --json` writes; SCENE.yaml what `--scene-out` writes (or any
problem file: a sampled one draws the scene of --seed, by default the plan's own seed). Exit 0: the
plan is verified; 1: it fails (the reason is printed); 2: bad input (a file that does not read, a
truncated JSON, a plan whose trajectories do not fit the problem's robot).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from . import robot_export
from .cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, UserError, command_parser, run_main
from .registry import domain_of
from .fileio import write_text_atomic
from .geometry import pose_from_ee_vector
from .motion import Trajectory
from .plan import Plan, PlanStep
from .problem import load_problem
from .scene_id import OVERRIDE_FLAG, check_plan_scene
from .solver import CLI_VERIFY, VERIFY, final_poses_key, verify_plan


def _velocities(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Joint velocities of a saved trajectory (the JSON keeps t and q): central differences, at rest at both ends."""
    if len(t) < 3:
        return np.zeros_like(q)
    qd = np.gradient(q, t, axis=0)
    qd[0] = qd[-1] = 0.0
    return qd


def plan_from_json(doc: Any, problem: Any, n_joints: int, where: str = "plan") -> Plan:
    """The Plan of a `tamp.solve --json` document; UserError naming the first thing that does not fit."""
    domain = domain_of(problem)
    if domain.parse_option is None:
        raise UserError(f"{where}: the {domain.name!r} domain cannot read saved plans")
    if not isinstance(doc, dict) or not isinstance(doc.get("plan"), list) or not doc["plan"]:
        raise UserError(f"{where}: expected a tamp.solve plan JSON with a non-empty 'plan' list")
    steps, options = [], []
    for i, item in enumerate(doc["plan"]):
        at = f"{where}: plan[{i}]"
        try:
            action = domain.parse_option(item["option"])
            label = str(item["action"])
            goal = pose_from_ee_vector([*item["goal"]["xyz"], *item["goal"]["rpy"]])
            gripper = float(item["gripper"])
            t = np.asarray(item["trajectory"]["t"], float)
            q = np.asarray(item["trajectory"]["q"], float)
            qd = np.asarray(item["trajectory"].get("qd", []), float)  # saved since plan files record it
        except (KeyError, TypeError, ValueError) as err:
            raise UserError(f"{at}: missing or malformed field ({err})") from None
        if domain.migrate_q is not None and q.ndim == 2:  # a plan file written before the domain's q changed
            try:
                q = domain.migrate_q(q)
            except ValueError as err:
                raise UserError(f"{at}: trajectory q: {err}") from None
            try:
                qd = domain.migrate_q(qd) if qd.ndim == 2 else qd
            except ValueError:
                qd = np.zeros(0)  # velocities that do not read: recomputed from t and q below
        if q.ndim != 2 or q.shape[1] != n_joints:
            raise UserError(f"{at}: trajectory q has rows of {q.shape[-1] if q.ndim else 0} values; the problem's "
                            f"robot has {n_joints} joints")
        if len(t) != len(q) or len(t) < 1 or np.any(np.diff(t) < 0) or not np.all(np.isfinite(q)):
            raise UserError(f"{at}: trajectory t and q do not match (lengths {len(t)} and {len(q)}, times increasing)")
        if len(t) == 1:
            t, q = np.array([0.0, 0.0]), np.vstack([q, q])
        if qd.shape != q.shape or not np.all(np.isfinite(qd)):
            qd = _velocities(t, q)
        steps.append(PlanStep(action, label, goal, gripper, q, Trajectory(t, q, qd)))
        if not options or options[-1] != action:
            options.append(action)
    return Plan(tuple(options), tuple(steps))


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = command_parser("python -m tamp.verify", description="Replay a saved plan on a scene and verify it.")
    ap.add_argument("scene", help="a scene file (tamp.solve --scene-out) or any problem file")
    ap.add_argument("plan", type=Path, help="a plan JSON written by tamp.solve --json")
    ap.add_argument("--seed", type=int, default=None, help="seed of a sampled problem's scene (default: the plan's)")
    ap.add_argument("--verify", choices=VERIFY, default=CLI_VERIFY, help="physics (default) or kinematic")
    ap.add_argument("--json", type=Path, help="write the verification record as JSON")
    ap.add_argument("--html", type=Path, help="write a meshcat recording of the replayed (simulated) run")
    robot_export.add_argument(ap)
    ap.add_argument(OVERRIDE_FLAG, action="store_true",
                    help="replay a plan made for another scene on purpose (otherwise refused, exit 2)")
    try:
        return ap.parse_args(argv)
    except SystemExit as e:
        raise SystemExit(EXIT_BAD_INPUT if e.code else 0)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        doc = json.loads(args.plan.read_text())
    except OSError as err:
        raise UserError(f"{args.plan}: cannot read ({err.strerror})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise UserError(f"{args.plan}: not valid JSON (truncated?): {err}") from None
    seed = args.seed if args.seed is not None else int(doc.get("seed", 0)) if isinstance(doc, dict) else 0
    problem = load_problem(args.scene, seed=seed)
    warning = check_plan_scene(doc, problem, str(args.plan), args.scene, args.allow_other_scene)
    if warning:
        print(warning, file=sys.stderr)
    domain = domain_of(problem)
    world = domain.make_world(problem, render=bool(args.html))
    if args.trajectory_out:
        robot_export.output_paths(args.trajectory_out)  # a bad suffix: refused before the replay
        export_limits = robot_export.check_world(world)
    state = world.initial_state()
    plan = plan_from_json(doc, problem, len(state.q), str(args.plan))
    ok, reason, frames, record = verify_plan(problem, world, state, plan, args.verify)
    kind = record["kind"]
    if record.get("note"):
        print(f"note: {record['note']}")
    print(f"{'VERIFIED' if ok else 'FAILED'} ({kind}): {len(plan.steps)} steps, {plan.duration:.1f} s of motion"
          + (f", {record['sim_time_s']:.1f} s simulated" if record.get("sim_time_s") else "")
          + ("" if ok else f": {reason}"))
    for name, pose in record[final_poses_key(domain)].items():
        print(f"  {name:10s} at {np.round(pose['xyz'], 3).tolist()}")
    if args.json:
        write_text_atomic(args.json, json.dumps({"problem": problem.name, "seed": seed, "verification": record}, indent=1))
        print(f"wrote {args.json}")
    if args.html and frames:
        from . import viz
        viz.write_html(world, frames, args.html,
                       title="" if ok else f"FAILED ({kind}): {reason}. This recording shows the replayed run that failed")
        print(f"wrote {args.html}")
    if args.trajectory_out and not robot_export.report(args.trajectory_out, plan, export_limits):
        return EXIT_FAILED
    return EXIT_OK if ok else EXIT_FAILED


if __name__ == "__main__":
    run_main(main)
