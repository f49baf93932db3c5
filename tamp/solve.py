"""Solve a problem: build the world, search options with a goal sampler, execute and verify.

    python -m tamp.solve PROBLEM.yaml [--format auto|ours|drake-tamp] [--seed N] [--split train|test]
        [--sampler learned|geometric|uniform]
        [--search mcts|greedy|pddl] [--iterations N] [--time-limit S] [--verify physics|kinematic]
        [--json OUT.json] [--scene-out SCENE.yaml] [--html OUT.html] [--meshcat] [--imagine OUT.png]
        [--execute closed-loop|open-loop [--noise XY,YAW] [--max-replans N]]   (tamp/closed_loop.py)

Exit 0: plan found and its execution verified (by default in the domain's physics simulator,
`Domain.simulate`; a domain without one falls back to its kinematic check and says so); 1: no plan
within the budget or execution failed (the reason is printed); 2: bad input (one line on stderr).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from . import closed_loop, robot_export
from .cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, UserError, command_parser, run_main
from .fileio import unwritable_reason, write_text_atomic
from .problem import import_notes, load_problem
from .registry import FORMATS, domain_of
from .robot import ARMS
from .search import SEARCHES, SearchConfig, check_search
from .solver import (CLI_VERIFY, DEFAULT_SAMPLER, SAMPLERS, VERIFY, check_weights_sampler, default_sampler_name,
                     result_json, sampler_for_problem, solve, summary, write_scene)


def weights_help() -> str:
    """--weights' help: a file, or a shipped model by name (learned.shipped), listed."""
    from learned.shipped import shipped_names  # the names only: no torch, no weights read

    return ("the learned sampler's weights: a file, or a shipped model by name (" + ", ".join(shipped_names()) +
            "; default: the domain's own; stack_prompted names objects by colour, so any colours)")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = command_parser("python -m tamp.solve", description="Plan and execute a problem of any domain "
                                 "(chosen by the problem file: stacking, navigation).")
    ap.add_argument("problem", help="problem YAML file (e.g. problems/stack_obstacle.yaml) or a shipped problem by name (e.g. stack_obstacle)")
    ap.add_argument("--format", choices=FORMATS, default="auto",
                    help="the problem file's format: auto (default: recognise it), ours, or drake-tamp "
                         "(rvl-lab-utoronto/drake-tamp's blocks worlds, converted; docs/blocksworld.md)")
    ap.add_argument("--robot", choices=sorted(ARMS), default=None,
                    help="plan with this arm in place of the problem file's (a drake-tamp file's is its Panda; "
                         "ours default to the UR5): docs/robots.md")
    ap.add_argument("--seed", type=int, default=0, help="seed of the scene and of the search (default 0)")
    ap.add_argument("--split", choices=("train", "test"), default=None,
                    help="a training world (the default) or a held-out one (test) of a file that holds some of "
                         "its content out of training (stack_random.yaml's held-out colours)")
    ap.add_argument("--sampler", choices=SAMPLERS, default=None,
                    help=f"goal sampler (default {DEFAULT_SAMPLER}; learned = the shipped network, from pixels)")
    ap.add_argument("--weights", default=None, metavar="FILE|NAME", help=weights_help())
    ap.add_argument("--iterations", type=int, default=SearchConfig.max_iterations,
                    help=f"search budget in iterations: decides the result (default {SearchConfig.max_iterations})")
    ap.add_argument("--time-limit", type=float, default=SearchConfig.plan_time_limit_s,
                    help=f"wall-clock safety cap in seconds (default {SearchConfig.plan_time_limit_s:g}): it only "
                         "stops a search that the iteration budget has not ended, and says so")
    ap.add_argument("--search", choices=["auto", *sorted(SEARCHES)], default="auto",
                    help="auto (default: pddl where the task has several surfaces or a restacking and the pddl "
                         "extra is installed, else mcts; the choice is printed), mcts (PUCT over options), greedy "
                         "(the papers' greedy search) or pddl (Fast Downward skeletons refined with the sampler; "
                         "pip install 'tamp-imagine[pddl]')")
    ap.add_argument("--verify", choices=VERIFY, default=CLI_VERIFY,
                    help="physics (default: run the plan in the domain's Drake simulator) or kinematic "
                         "(the fast quasi-static rules)")
    ap.add_argument("--json", type=Path, help="write the plan and statistics as JSON")
    ap.add_argument("--scene-out", type=Path, help="write the (sampled) scene as an explicit problem file, every "
                    "pose given (replay a plan on it: python -m tamp.verify SCENE.yaml PLAN.json)")
    ap.add_argument("--html", type=Path, help="write a standalone meshcat recording of the executed plan "
                    "(with --verify physics, the objects move as simulated)")
    ap.add_argument("--meshcat", action="store_true", help="serve the animated plan on localhost and wait")
    ap.add_argument("--imagine", type=Path, help="write a grid of imagined goal images (learned sampler)")
    talk = ap.add_mutually_exclusive_group()
    talk.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr while searching")
    talk.add_argument("-v", "--verbose", action="store_true",
                      help="also show, for a plan found, every option's proposals and why they were rejected")
    closed_loop.add_arguments(ap)
    robot_export.add_argument(ap)
    try:
        return ap.parse_args(argv)
    except SystemExit as e:  # argparse already printed one line of usage error
        raise SystemExit(EXIT_BAD_INPUT if e.code else 0)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise UserError(f"--time-limit: expected a positive, finite number of seconds, got {args.time_limit}")
    exports = robot_export.output_paths(args.trajectory_out) if args.trajectory_out else []
    for flag, path in (("--json", args.json), ("--html", args.html), ("--imagine", args.imagine),
                       *((robot_export.FLAG, p) for p in exports)):
        reason = path is not None and unwritable_reason(path)
        if reason:  # found before planning, not after it
            raise UserError(f"{flag} {path}: cannot write the file: {reason}")
    if args.iterations < 1:
        raise UserError(f"--iterations: expected a whole number >= 1, got {args.iterations}")
    problem = load_problem(args.problem, seed=args.seed, split=args.split, format=args.format, robot=args.robot)
    for note in import_notes(problem):
        print(f"note: {note}", file=sys.stderr)
    name = args.sampler or default_sampler_name()
    if args.imagine and name != "learned":
        raise UserError("--imagine: needs the learned sampler (--sampler learned)")
    if args.imagine and args.search == "pddl":
        raise UserError("--imagine: draws the MCTS or greedy search tree (--search mcts|greedy), not --search pddl")
    check_search(args.search)
    if args.search == "auto" and args.imagine:  # the grid draws a search tree: MCTS's
        args.search = "mcts"
    if args.scene_out:
        write_scene(problem, args.scene_out)
        print(f"wrote {args.scene_out}")
    world = domain_of(problem).make_world(problem)
    if args.trajectory_out:
        if args.execute:
            raise UserError(f"{robot_export.FLAG}: not available with --execute (it exports a planned trajectory)")
        export_limits = robot_export.check_world(world)
    check_weights_sampler(name, args.weights)  # before anything is written
    if args.execute:  # option by option with execution noise (tamp/closed_loop.py)
        sampler = sampler_for_problem(name, problem, args.seed, weights=args.weights)
        return closed_loop.run_cli(args, problem, world, sampler, name)
    # a name solve() resolves (sampler_for_problem), or with --weights the sampler built here the same way
    chosen = name if args.weights is None else sampler_for_problem(name, problem, args.seed, bool(args.imagine),
                                                                     args.weights)
    from .progress import SearchProgress

    result = solve(problem, chosen, seed=args.seed, plan_time_limit_s=args.time_limit, max_iterations=args.iterations,
                   world=world, search=args.search, verify=args.verify, images=bool(args.imagine),
                   progress=None if args.quiet else SearchProgress())
    print(summary(result, verbose=args.verbose))
    if args.imagine:
        from .attempt import imagine_rows
        from .imagine import imagination_grid

        rows, title = imagine_rows(result.search)  # a failed search: its deepest attempt
        print(f"wrote {imagination_grid(world, rows, args.imagine, title=title)}")
    if args.json:
        from .plan_record import annotate

        write_text_atomic(args.json, json.dumps(annotate(result_json(result), result.plan, world, problem), indent=1))
        print(f"wrote {args.json}")
    if args.html or args.meshcat:
        from . import viz
        from .attempt import colliding_bodies, recording

        frames, caption = recording(result, world)  # a failed solve: what it attempted, and it says so
        if args.html:
            viz.write_html(world, frames, args.html, title=caption, highlight=colliding_bodies(result))
            print(f"wrote {args.html}")
            if caption and not result.success:
                print(f"note: {args.html}: {caption}", file=sys.stderr)
        if args.meshcat:
            url = viz.serve(world, frames)
            print(f"meshcat: {url}  (Ctrl-C to quit)")
            try:
                while True:
                    time.sleep(1)
            except KeyboardInterrupt:
                pass
    if args.trajectory_out:
        if not result.success:
            print(f"{robot_export.FLAG} {args.trajectory_out}: not written: "
                  f"{'no plan' if result.plan is None else 'the plan failed verification'}", file=sys.stderr)
        elif not robot_export.report(args.trajectory_out, result.plan, export_limits):
            return EXIT_FAILED
    return EXIT_OK if result.success else EXIT_FAILED


if __name__ == "__main__":
    run_main(main)
