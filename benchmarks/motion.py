"""Motion-planning benchmark: random feasible queries in sampled stack_obstacle scenes.

    python benchmarks/motion.py --queries 200 --seed 0 [--robot panda] [--ray [ADDRESS]]

Half the queries move the bare arm, half carry a block. Starts and goals are top-down TCP poses
5-30 cm above random table points of the block region, solved on the arm's usual elbow-up IK
branch (the UR5's elbow up; another arm's: nearest its home) and collision-free, for the scene's arm (`--robot`:
another one in its place, as `tamp.solve --robot`). Reports success within the time limit, planning times (including the
certification of every returned path), edge checks and path lengths; then the same queries with
OMPL's per-state validity checking (DiscreteMotionValidator, ~0.02 rad steps) for comparison. With `--ray`,
each scene's queries are one Ray task (on a local instance, or a cluster's head address): the same queries, seeds
and paths as one process; the times are each task's own, and a task's first query pays its fresh process's
warm-up (give each task many queries, `--per-scene`, before comparing times with a one-process run).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from tamp.motion import DEFAULT_MAX_CHECKS, MotionError
from tamp.arm import MotionPlanner, certify_path
from tamp.domains.stack.world import World

ROOT = Path(__file__).resolve().parent.parent

ELBOW_UP = np.array([0.30, -1.33, -1.80, -0.27, 1.50, 1.60])
DOWN = np.diag([1.0, -1.0, -1.0])


def tcp_down(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    X = np.eye(4)
    X[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ DOWN
    X[:3, 3] = [x, y, z]
    return X


def load_scene(seed: int, robot: str | None = None):
    """A sampled stack_obstacle Problem (tamp.problem), with `robot` in place of its UR5 when given."""
    from tamp.problem import load_problem
    return load_problem(str(ROOT / "problems" / "stack_obstacle.yaml"), seed, robot=robot)


def usual_configuration(world: World) -> np.ndarray:
    """The branch queries are solved near: the UR5's elbow up; another arm's home turned at its first joint to face
    the block region (-x of the base), as far as that joint's limits allow."""
    robot = world.robot_description
    if robot.dof == len(ELBOW_UP) and robot.within_limits(ELBOW_UP):
        return ELBOW_UP
    q = np.array(robot.home, float)
    q[0] = np.clip(np.pi, robot.lower[0], robot.upper[0])
    return q


def sample_config(world: World, state, rng) -> tuple[np.ndarray, np.ndarray]:
    """A collision-free configuration near the usual one with the TCP pointing down over the block region."""
    usual = usual_configuration(world)
    while True:
        X = tcp_down(rng.uniform(-0.64, -0.28), rng.uniform(-0.32, 0.32), rng.uniform(0.05, 0.30),
                     rng.uniform(-np.pi / 2, np.pi / 2))
        sols = world.ik(X, q_near=usual)
        if not sols:
            continue
        q = min(sols, key=lambda s: float(np.linalg.norm(s - usual)))
        if np.linalg.norm(q - usual) < 2.5 and world.collision_free(q, state):
            return q, X


def make_queries(n: int, seed: int, per_scene: int, blocked: bool = False, goal_config: bool = False,
                 robot: str | None = None):
    """n (world, state, start q, goal pose, held) queries; `blocked`: only those whose straight
    joint-space line to the elbow-up goal collides (the queries that need a search); `goal_config`: the
    goal as its elbow-up configuration instead of its pose; `robot`: the arm in the UR5's place."""
    rng = np.random.default_rng(seed + (7919 if blocked else 0))
    queries, worlds = [], []
    for i in range(int(np.ceil(n / per_scene))):
        world = World(load_scene(seed * 1000 + i, robot), render=False)
        worlds.append(world)
        base = world.initial_state()
        for k in range(per_scene):
            if len(queries) >= n:
                break
            held = len(queries) % 2 == 1
            state = base
            if held:
                name = world.problem.blocks[rng.integers(len(world.problem.blocks))].name
                state = base.grasped(name, np.eye(4), 0.05)
            q0, X0 = sample_config(world, state, rng)
            while True:
                q1, X1 = sample_config(world, state, rng)
                if np.linalg.norm(X1[:3, 3] - X0[:3, 3]) <= 0.1:
                    continue
                if not blocked or not world.edge_collision_free(q0, q1, state):
                    break
                q0, X0 = sample_config(world, state, rng)
            queries.append((world, state, q0, q1 if goal_config else X1, held))
    return queries


MODES = {  # name: (MotionPlanner edge_check, edge validator?)
    "edge": ("bisect", True),
    "edge-drake": ("drake", True),
    "per-state": ("bisect", False),
}
LABELS = {
    "edge": "edge validator (one Python MotionValidator call per OMPL motion; Drake batch checks, bisection order)",
    "edge-drake": "edge validator calling world.edge_collision_free (Drake CheckEdgeCollisionFree, sequential)",
    "per-state": "per-state validity (OMPL DiscreteMotionValidator, 0.02 rad, Python call per state)",
}


def plan_one(world, state, q0, X1, held, *, mode: str, time_limit: float, max_checks: int, seed: int,
             recheck: bool) -> dict:
    edge_check, edge_validator = MODES[mode]
    planner = MotionPlanner(world, seed=seed, max_checks=max_checks, edge_check=edge_check)
    t = time.perf_counter()
    try:
        p = planner.plan(q0, X1, state, edge_validator=edge_validator)
    except MotionError as e:
        return dict(ok=False, t=time.perf_counter() - t, cert=0.0, edges=0, states=0, before=np.nan,
                    after=np.nan, direct=False, held=held, attempts=0, error=str(e))
    if recheck:
        assert certify_path(world, p.waypoints, state)
    return dict(ok=p.certified and p.planning_time_s <= time_limit, t=p.planning_time_s, cert=p.certify_time_s,
                edges=p.edge_checks, states=p.state_checks, before=p.length_before_simplify, after=p.length_after,
                direct=p.planner == "direct", held=held, attempts=p.attempts)


def run(queries, modes, *, time_limit: float, max_checks: int, seed: int, recheck: bool, offset: int = 0) -> dict:
    """Rows per mode; the modes run query by query in alternating order, so that load drift on
    a shared machine hits all of them alike. `offset`: the first query's index in the whole run."""
    rows = {m: [] for m in modes}
    for j, q in enumerate(queries):
        i = offset + j
        for m in (modes if i % 2 == 0 else modes[::-1]):
            rows[m].append(plan_one(*q, mode=m, time_limit=time_limit, max_checks=max_checks, seed=seed + i,
                                    recheck=recheck))
    return rows


def scene_rows(k: int, n: int, seed: int, per_scene: int, blocked: bool, robot, modes, time_limit: float,
               max_checks: int, recheck: bool) -> tuple[int, dict]:
    """Scene k's queries and rows, as a run of all n makes them (one random stream draws every scene's queries
    in turn, so the scenes before k are drawn again): one Ray task of `--ray`."""
    queries = make_queries(min(n, (k + 1) * per_scene), seed, per_scene, blocked, robot=robot)[k * per_scene:]
    return k, run(queries, modes, time_limit=time_limit, max_checks=max_checks, seed=seed, recheck=recheck,
                  offset=k * per_scene)


def rows_on_ray(n: int, seed: int, per_scene: int, blocked: bool, robot, modes, time_limit: float, max_checks: int,
                recheck: bool, address: str | None) -> dict:
    """The rows of a run of n queries, one Ray task a scene, in the order one process gives them."""
    from tamp.parallel import ray_results

    tasks = [(k, n, seed, per_scene, blocked, robot, modes, time_limit, max_checks, recheck)
             for k in range(int(np.ceil(n / per_scene)))]
    parts = dict(ray_results(scene_rows, tasks, address))
    return {m: [r for k in sorted(parts) for r in parts[k][m]] for m in modes}


def summarize(rows, label: str) -> dict:
    t = np.array([r["t"] for r in rows]) * 1e3
    cert = np.array([r["cert"] for r in rows]) * 1e3
    ok = np.array([r["ok"] for r in rows])
    held = np.array([r["held"] for r in rows])
    direct = np.array([r["direct"] for r in rows])
    edges = np.array([r["edges"] for r in rows])
    before = np.array([r["before"] for r in rows])
    after = np.array([r["after"] for r in rows])
    print(f"== {label}: {len(rows)} queries ({(~held).sum()} free, {held.sum()} holding a block)")
    print(f"  success within limit : {ok.mean() * 100:.1f}%  (free {ok[~held].mean() * 100:.1f}%, "
          f"holding {ok[held].mean() * 100:.1f}%)")
    print(f"  straight line free   : {direct.mean() * 100:.1f}% of queries")
    print(f"  planning time [ms]   : median {np.median(t):.1f}  p95 {np.percentile(t, 95):.1f}  "
          f"max {t.max():.1f}  mean {t.mean():.1f}   (includes certification)")
    print(f"  certification [ms]   : median {np.median(cert):.1f}  p95 {np.percentile(cert, 95):.1f}")
    s = t - cert
    print(f"  search+simplify [ms] : median {np.median(s):.1f}  p95 {np.percentile(s, 95):.1f}")
    print(f"  edge checks / query  : median {np.median(edges):.0f}  mean {edges.mean():.1f}  "
          f"p95 {np.percentile(edges, 95):.0f}")
    m = ok & ~direct
    if m.any():
        print(f"  path length [rad]    : before simplify median {np.nanmedian(before[m]):.2f}  "
              f"after {np.nanmedian(after[m]):.2f}   (planned, non-straight queries: {m.sum()})")
    print(f"  path length [rad]    : all successful, after: median {np.nanmedian(after[ok]):.2f}")
    repaired = np.array([r["attempts"] > 1 for r in rows])
    print(f"  certification        : rejected an edge (re-planned it) in {repaired.sum()} queries; "
          f"every returned path certified")
    errors = [r["error"] for r in rows if "error" in r]
    for e in sorted(set(errors)):
        print(f"  failure x{errors.count(e)}: {e}")
    return dict(t=t, s=s)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=1.0, help="a query counts as a success within this many s")
    ap.add_argument("--max-checks", type=int, default=DEFAULT_MAX_CHECKS, help="validity checks a query may spend")
    ap.add_argument("--per-scene", type=int, default=20)
    ap.add_argument("--blocked", type=int, default=None,
                    help="queries whose straight line collides (default: as many as --queries; 0: none)")
    ap.add_argument("--no-compare", action="store_true", help="skip the per-state validity comparison")
    ap.add_argument("--recheck", action="store_true", help="re-certify every returned path once more")
    ap.add_argument("--robot", default=None, help="the arm in the UR5's place (panda)")
    ap.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                    help="one Ray task a scene: a local Ray instance, or the cluster at ADDRESS (HEAD:6379); the "
                         "same queries and paths as one process")
    args = ap.parse_args(argv)
    sets = [("sampled queries", False, args.queries)]
    n_blocked = args.queries if args.blocked is None else args.blocked
    if n_blocked:
        sets.append(("straight line blocked", True, n_blocked))
    for title, blocked, n in sets:
        t0 = time.perf_counter()
        modes = ["edge"] if args.no_compare else list(MODES)
        scenes = int(np.ceil(n / args.per_scene))
        if args.ray is not None:
            rows = rows_on_ray(n, args.seed, args.per_scene, blocked, args.robot, modes, args.time_limit,
                               args.max_checks, args.recheck, args.ray or None)
            print(f"#### {title}: {n} queries in {scenes} sampled scenes, one Ray task a scene "
                  f"({time.perf_counter() - t0:.1f} s in all); RRTConnect, {args.max_checks} checks, success within "
                  f"{args.time_limit:g} s, seed {args.seed}")
        else:
            queries = make_queries(n, args.seed, args.per_scene, blocked, robot=args.robot)
            print(f"#### {title}: {len(queries)} queries in {scenes} sampled scenes "
                  f"(made in {time.perf_counter() - t0:.1f} s); RRTConnect, {args.max_checks} checks, success within {args.time_limit:g} s, "
                  f"seed {args.seed}")
            rows = run(queries, modes, time_limit=args.time_limit, max_checks=args.max_checks, seed=args.seed,
                       recheck=args.recheck)
        stats = {m: summarize(rows[m], LABELS[m]) for m in modes}
        base = stats["edge"]
        for m in modes[1:]:
            o = stats[m]
            print(f"== time ratio {m} / edge: total mean {o['t'].mean() / base['t'].mean():.2f}x, "
                  f"median {np.median(o['t']) / np.median(base['t']):.2f}x; search+simplify mean "
                  f"{o['s'].mean() / base['s'].mean():.2f}x, median {np.median(o['s']) / np.median(base['s']):.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
