"""Path quality: certified path length where the straight joint line collides, before and after shortcutting.

    python benchmarks/paths.py --queries 100 --seed 0 [--mplib /tmp/mplib-venv/bin/python]
        [--pyroboplan /tmp/pyrobo-venv/bin/python] [--robot panda]

Queries as in benchmarks/motion.py (stack_obstacle scenes sampled per seed, collision-free
elbow-up start and goal configurations with the TCP pointing down 5-30 cm over the block region,
half of them carrying a block), kept only where the straight joint line collides. Each query is
planned twice in the same run, query by query in alternating order: `old` (OMPL's simplification
and the greedy vertex shortcut: `shortcut_checks=0`) and `new` (the default: plus
`random_shortcut`'s counted edge checks). Lengths are joint-space L2 (tamp.motion.path_length).

With `--mplib PYTHON`, mplib's RRTConnect (its `Planner` defaults: range 0.1, 1 s, simplify) plans
the same queries in that interpreter (mplib is not a dependency of this project: install it in a
separate venv, `python3 -m venv /tmp/mplib-venv && /tmp/mplib-venv/bin/pip install mplib==0.2.1
numpy`). It gets the arm's URDF (the UR5's primitive geometry; with `--robot panda` the Panda's, its meshes
beside it), the table, obstacle and blocks as FCL boxes and
the held block as a box attached at the TCP; its returned polylines are checked with our own
certifier (tamp.arm.certify_path), and the paired ratios ours / mplib (length and planning time) are printed
for all queries both solved and for those where mplib's path is itself collision-free. The planners take
turns, `--chunk` queries at a time (ours, then each peer's in a fresh worker), so that all meet the same load.

With `--pyroboplan PYTHON` (a venv with `pip install pyroboplan`: pinocchio and coal), pyroboplan's
bidirectional RRT-Connect (step half the mplib range, goal bias 0.15, then its `shortcut_path`) plans the same
queries on the same URDF (pinocchio reads it), the scene as coal boxes, the held block attached at the TCP
and kept clear of everything but the hand and fingers, the fingers fixed; its paths go through the same checks.
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

from motion import load_scene, make_queries, sample_config  # benchmarks/motion.py (this script's folder is on sys.path)

from tamp.domains.stack.world import HELD_MARGIN, World
from tamp.motion import DEFAULT_MAX_CHECKS, MotionError, path_length
from tamp.arm import MotionPlanner, certify_path
from tamp.motion.ompl_planner import SHORTCUT_CHECKS
from tamp.arm.planner import BOUNDS_MARGIN, search_bounds


def plan_ours(world, state, q0, q1, *, shortcut_checks: int, max_checks: int, seed: int) -> dict:
    planner = MotionPlanner(world, seed=seed, max_checks=max_checks, shortcut_checks=shortcut_checks)
    try:
        p = planner.plan(q0, q1, state)
    except MotionError as e:
        return dict(ok=False, error=str(e))
    return dict(ok=p.certified, length=p.length_after, t=p.planning_time_s, cert_t=p.certify_time_s,
                checks=p.edge_checks + p.state_checks, shortcut=p.extras.get("shortcut_checks", 0),
                waypoints=len(p.waypoints), repairs=p.attempts - 1, direct=p.planner == "direct",
                rejected=p.extras.get("shortcut_rejected", False), sc_t=p.extras.get("shortcut_time_s", 0.0),
                path=p.waypoints)


def motion_time(world, state, path: np.ndarray) -> float:
    """Duration of the certified time parameterization (as the solve executes it)."""
    planner = MotionPlanner(world)
    from tamp.motion import JointPath
    jp = JointPath(path, "given", 0.0, 0, 0, 0.0, path_length(path), True)
    return planner.trajectory(jp, state).duration


# ----- mplib, run in its own interpreter --------------------------------------------------------
MPLIB_WORKER = textwrap.dedent('''
    import json, sys, time
    import numpy as np
    from mplib import Planner
    from mplib.pymp import Pose, set_global_seed
    from mplib.collision_detection import fcl

    spec = json.load(open(sys.argv[1]))
    group, dof = spec["tcp"], len(spec["joints"])
    srdf = spec["srdf"] or Planner(spec["urdf"], move_group=group).srdf  # the model's own, or generated once
    text = open(spec["urdf"]).read()
    out = []
    for k, q in enumerate(spec["queries"]):
        # our search box as mplib's joint limits: with the URDF's +-2 pi limits mplib also plans to the
        # goal's 2 pi aliases (a swing of the base all the way round); we plan to the goal itself
        t = text
        for name, (lo, hi) in zip(spec["joints"], q["limits"]):
            i = t.index(f'<joint name="{name}"')
            j = t.index("<limit", i)
            e = t.index("/>", j)
            t = t[:j] + f'<limit lower="{lo!r}" upper="{hi!r}" effort="150" velocity="3.14"' + t[e:]
        urdf = spec["urdf"].replace(".urdf", f"_q{k}.urdf")
        open(urdf, "w").write(t)
        planner = Planner(urdf, move_group=group, srdf=srdf)
        world = planner.planning_world
        tcp = planner.link_name_2_idx[group]
        names = []
        for k, (size, X) in enumerate(q["boxes"]):
            name = f"box{k}"
            obj = fcl.FCLObject(name, Pose(np.array(X, float)), [fcl.CollisionObject(fcl.Box(np.array(size, float)))],
                                [Pose()])
            world.add_object(obj)
            names.append(name)
        full = np.array(q["start"] + [q["finger"]] * spec["fingers"], float)
        planner.robot.set_qpos(full, True)
        if q["held"] is not None:
            size, X = q["held"]
            world.attach_box(np.array(size, float), planner.robot.get_name(), tcp, Pose(np.array(X, float)))
        set_global_seed(int(q["seed"]))
        t = time.perf_counter()
        status, path = planner.planner.plan(full[:dof], [np.array(q["goal"], float)], time=spec["time"],
                                            range=spec["range"], simplify=True)
        dt = time.perf_counter() - t
        rec = {"status": status, "t": dt}
        if status == "Exact solution":
            rec["path"] = np.asarray(path, float).reshape(-1, dof).tolist()
            try:
                _, pos, _, _, dur = planner.TOPP(np.asarray(path, float), spec["time_step"])
                rec["topp"] = np.asarray(pos, float).tolist()
                rec["duration"] = float(dur)
            except Exception as e:  # noqa: BLE001
                rec["topp_error"] = str(e)
        out.append(rec)
    json.dump(out, open(sys.argv[2], "w"))
''')


# ----- pyroboplan, run in its own interpreter ----------------------------------------------------
PYROBOPLAN_WORKER = textwrap.dedent('''
    import json, os, sys, time
    import numpy as np
    import coal
    import pinocchio
    from pyroboplan.planning.path_shortcutting import shortcut_path
    from pyroboplan.planning.rrt import RRTPlanner, RRTPlannerOptions

    spec = json.load(open(sys.argv[1]))
    urdf = spec["urdf"]
    base, base_geoms, _ = pinocchio.buildModelsFromUrdf(urdf, package_dirs=[os.path.dirname(urdf)])
    arm = [base.joints[base.getJointId(n)].idx_q for n in spec["joints"]]
    fingers = [i for i in range(base.nq) if i not in arm]
    tcp = base.frames[base.getFrameId(spec["tcp"])]
    gripper = {tcp.parentFrame} | {base.getFrameId(n) for n in spec["finger_bodies"] if base.existFrame(n)}
    out = []
    for q in spec["queries"]:
        model = pinocchio.Model(base)
        geoms = base_geoms.copy()
        robot = list(range(geoms.ngeoms))
        geoms.addAllCollisionPairs()
        if spec["srdf"]:
            pinocchio.removeCollisionPairs(model, geoms, spec["srdf"])
        else:  # no SRDF (the UR5's model): links on one joint or on a joint and its parent never count
            for k in reversed(range(len(geoms.collisionPairs))):
                p = geoms.collisionPairs[k]
                a, b = (geoms.geometryObjects[i].parentJoint for i in (p.first, p.second))
                if a == b or model.parents[a] == b or model.parents[b] == a:
                    geoms.removeCollisionPair(p)
        lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
        for i, (a, b) in zip(arm, q["limits"]):  # our search box as its joint limits, as mplib gets them
            lo[i], hi[i] = a, b
        for i in fingers:  # the fingers stay where they are
            lo[i] = hi[i] = q["finger"]
        model.lowerPositionLimit, model.upperPositionLimit = lo, hi
        boxes = []
        for k, (size, X) in enumerate(q["boxes"]):
            boxes.append(geoms.addGeometryObject(pinocchio.GeometryObject(f"box{k}", 0, pinocchio.SE3(np.array(X)),
                                                                          coal.Box(*size))))
        for g in robot:
            for b in boxes:
                geoms.addCollisionPair(pinocchio.CollisionPair(g, b))
        if q["held"] is not None:  # the held block at the TCP, clear of everything but the hand that grips it
            size, X = q["held"]
            held = geoms.addGeometryObject(pinocchio.GeometryObject(
                "held", tcp.parentJoint, tcp.placement * pinocchio.SE3(np.array(X)), coal.Box(*size)))
            for g in robot:
                if geoms.geometryObjects[g].parentFrame not in gripper:
                    geoms.addCollisionPair(pinocchio.CollisionPair(g, held))
            for b in boxes:
                geoms.addCollisionPair(pinocchio.CollisionPair(held, b))
        start, goal = np.zeros(model.nq), np.zeros(model.nq)
        start[arm], goal[arm] = q["start"], q["goal"]
        start[fingers] = goal[fingers] = q["finger"]
        options = RRTPlannerOptions(max_step_size=spec["step"], rrt_connect=True, bidirectional_rrt=True,
                                    max_planning_time=spec["time"], rng_seed=int(q["seed"]), fast_return=True,
                                    goal_biasing_probability=0.15)
        t = time.perf_counter()
        path = RRTPlanner(model, geoms, options).plan(start, goal)
        if path is not None:
            path = shortcut_path(model, geoms, path, max_step_size=spec["step"])
        rec = {"t": time.perf_counter() - t}
        if path is not None:
            rec["path"] = np.asarray(path, float)[:, arm].tolist()
        out.append(rec)
    json.dump(out, open(sys.argv[2], "w"))
''')


TABLE_DROP = 0.001  # m


def scene_boxes(world: World, state) -> list:
    """The table, obstacles and every block not held, as (size, 4x4 pose) boxes."""
    p = world.problem
    t = p.table
    boxes = []
    X = np.eye(4)
    # the top TABLE_DROP under the base, which stands on it: mplib counts that touch as a collision (our checker
    # ignores two bodies welded to the world), so every start would be invalid for an arm whose base link reaches
    # its foot (the Panda's)
    X[:3, 3] = [t.center_xy[0], t.center_xy[1], t.top_z - TABLE_DROP - t.size[2] / 2]
    boxes.append((list(map(float, t.size)), X.tolist()))
    for o in p.obstacles:
        c, s = np.cos(o.yaw), np.sin(o.yaw)
        X = np.eye(4)
        X[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
        X[:3, 3] = o.position
        boxes.append((list(map(float, o.size)), X.tolist()))
    for b in p.blocks:
        if b.name != state.held:
            boxes.append(([float(b.size)] * 3, np.asarray(state.object_poses[b.name], float).tolist()))
    return boxes


def run_peer(peer: str, python: str, queries, seed: int, planning_time: float, rrt_range: float) -> list[dict]:
    """One chunk of queries planned by a peer ("mplib" or "pyroboplan") in its own interpreter: a row per query."""
    tmp = Path(tempfile.mkdtemp(prefix=f"tamp-{peer}-"))
    robot = queries[0][0].robot_description
    model = Path(robot.model_file)
    shutil.copytree(model.parent, tmp / "model")  # the URDF with its meshes (relative paths) beside it
    urdf = tmp / "model" / model.name
    srdf = urdf.with_suffix(".srdf")  # a model's own SRDF (the Panda's: its adjacent links never collide)
    spec = {"urdf": str(urdf), "srdf": str(srdf) if srdf.is_file() else None, "joints": list(robot.joint_names),
            "tcp": robot.tcp_frame,
            "fingers": len(robot.gripper.finger_joints), "time": planning_time, "range": rrt_range, "time_step": 0.1,
            "step": rrt_range / 2, "finger_bodies": list(robot.gripper.finger_bodies),
            "queries": []}
    for i, (world, state, q0, q1, held) in enumerate(queries):
        h = None
        if held:
            size = next(b.size for b in world.problem.blocks if b.name == state.held) - 2 * HELD_MARGIN
            h = ([float(size)] * 3, np.asarray(state.grasp, float).tolist())
        lo, hi = search_bounds(q0, q1[None], BOUNDS_MARGIN, world.robot_description.lower,
                               world.robot_description.upper)
        spec["queries"].append({"limits": np.c_[lo, hi].tolist(),
                                "boxes": scene_boxes(world, state), "start": list(map(float, q0)),
                                "goal": list(map(float, q1)), "finger": float(min(max(state.gripper, 0), robot.gripper.max_opening) / 2),
                                "held": h, "seed": seed + i + 1})
    (tmp / "spec.json").write_text(json.dumps(spec))
    (tmp / "worker.py").write_text(MPLIB_WORKER if peer == "mplib" else PYROBOPLAN_WORKER)
    r = subprocess.run([python, str(tmp / "worker.py"), str(tmp / "spec.json"), str(tmp / "out.json")],
                       capture_output=True, text=True, cwd=tmp)
    if r.returncode != 0:
        raise RuntimeError(f"{peer} worker failed (exit {r.returncode}): {r.stderr.strip()[-2000:]}")
    return json.loads((tmp / "out.json").read_text())


def penetration(world: World, state, path: np.ndarray, step: float = 0.002) -> float:
    """Deepest penetration (m, >= 0) of the robot into anything along the polyline, at `step` rad."""
    deepest = 0.0
    world.sync_held(state)
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        for k in range(n + 1):
            q = a + (b - a) * k / n
            if world.collision_free(q, state):
                continue
            d = world.checker.CalcRobotClearance(world.positions(q, state), 0.0).distances()
            if len(d):
                deepest = max(deepest, float(-d.min()))
    return deepest


def med(x) -> float:
    x = np.asarray(x, float)
    return float(np.median(x)) if len(x) else float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-scene", type=int, default=20)
    ap.add_argument("--max-checks", type=int, default=DEFAULT_MAX_CHECKS)
    ap.add_argument("--shortcut-checks", type=int, default=SHORTCUT_CHECKS, help="the new mode's shortcut allowance")
    ap.add_argument("--mplib", default=None, metavar="PYTHON", help="an interpreter with mplib 0.2.1 installed")
    ap.add_argument("--mplib-time", type=float, default=1.0, help="mplib's planning time per query (s)")
    ap.add_argument("--mplib-range", type=float, default=0.1, help="mplib's RRT range (its default)")
    ap.add_argument("--pyroboplan", default=None, metavar="PYTHON", help="an interpreter with pyroboplan installed")
    ap.add_argument("--pyroboplan-time", type=float, default=5.0, help="pyroboplan's planning time per query (s)")
    ap.add_argument("--motion-time", action="store_true", help="also time-parameterize every path (slow)")
    ap.add_argument("--robot", default=None, help="the arm in the UR5's place (panda)")
    ap.add_argument("--chunk", type=int, default=10, help="queries planned by ours, then by mplib, in turn")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    queries = make_queries(args.queries, args.seed, args.per_scene, blocked=True, goal_config=True, robot=args.robot)
    print(f"#### {len(queries)} queries whose straight joint line collides, in "
          f"{int(np.ceil(args.queries / args.per_scene))} stack_obstacle scenes (seed {args.seed}, made in "
          f"{time.perf_counter() - t0:.1f} s); RRTConnect, {args.max_checks} checks a query")
    modes = {"old": 0, "new": args.shortcut_checks}
    rows = {m: [] for m in modes}
    peers = {name: python for name, python in (("mplib", args.mplib), ("pyroboplan", args.pyroboplan)) if python}
    limits = {"mplib": args.mplib_time, "pyroboplan": args.pyroboplan_time}
    peer_rows = {name: [] for name in peers}
    peer_error: dict = {}
    peer_wall = {name: 0.0 for name in peers}
    for lo in range(0, len(queries), args.chunk):  # ours and mplib's in turn, chunk by chunk: the same load on both
        for i in range(lo, min(lo + args.chunk, len(queries))):
            world, state, q0, q1, held = queries[i]
            for m in (list(modes) if i % 2 == 0 else list(modes)[::-1]):
                r = plan_ours(world, state, q0, q1, shortcut_checks=modes[m], max_checks=args.max_checks,
                              seed=args.seed + i)
                if r["ok"]:
                    assert certify_path(world, r["path"], state)  # independent re-check of the returned path
                    if args.motion_time:
                        r["motion_t"] = motion_time(world, state, r["path"])
                rows[m].append(r)
        for name, python in peers.items():
            if name in peer_error:
                continue
            t = time.perf_counter()
            try:  # seeds as one run of all queries: seed + i + 1
                peer_rows[name] += run_peer(name, python, queries[lo:lo + args.chunk], args.seed + lo, limits[name],
                                            args.mplib_range)
            except (RuntimeError, OSError) as e:
                peer_error[name] = e
            peer_wall[name] += time.perf_counter() - t

    ok = np.array([rows["old"][i]["ok"] and rows["new"][i]["ok"] for i in range(len(queries))])
    for m in modes:
        rs = [r for r, k in zip(rows[m], ok) if k]
        print(f"== {m} (shortcut_checks={modes[m]}): {sum(r['ok'] for r in rows[m])}/{len(queries)} certified; "
              f"over the {ok.sum()} both solved:")
        print(f"  path length [rad]   : median {med([r['length'] for r in rs]):.3f}  mean "
              f"{np.mean([r['length'] for r in rs]):.3f}")
        print(f"  checks / query      : median {med([r['checks'] for r in rs]):.0f}  (shortcut's: median "
              f"{med([r['shortcut'] for r in rs]):.0f}, mean {np.mean([r['shortcut'] for r in rs]):.1f}, "
              f"max {max(r['shortcut'] for r in rs)})")
        print(f"  planning time [ms]  : median {med([r['t'] for r in rs]) * 1e3:.1f}  p95 "
              f"{np.percentile([r['t'] for r in rs], 95) * 1e3:.1f}  (certification median "
              f"{med([r['cert_t'] for r in rs]) * 1e3:.1f})")
        print(f"  waypoints           : median {med([r['waypoints'] for r in rs]):.0f}; certification re-planned "
              f"an edge in {sum(r['repairs'] > 0 for r in rs)} queries; the shortcut's time median "
              f"{med([r['sc_t'] for r in rs]) * 1e3:.1f} ms, its path rejected by certification in "
              f"{sum(r['rejected'] for r in rs)}")
        if args.motion_time:
            print(f"  motion time [s]     : median {med([r['motion_t'] for r in rs]):.3f}  sum "
                  f"{np.sum([r['motion_t'] for r in rs]):.2f}")
    old = [r for r, k in zip(rows["old"], ok) if k]
    new = [r for r, k in zip(rows["new"], ok) if k]
    ratio = np.array([n["length"] / o["length"] for n, o in zip(new, old)])
    print(f"== new / old, paired: length median {np.median(ratio):.3f}x (mean {ratio.mean():.3f}x, "
          f"worst {ratio.max():.3f}x); planning time median "
          f"{med([n['t'] for n in new]) / med([o['t'] for o in old]):.2f}x; extra checks median "
          f"{med([n['checks'] - o['checks'] for n, o in zip(new, old)]):.0f}")
    if args.motion_time:
        mt = np.array([n["motion_t"] / o["motion_t"] for n, o in zip(new, old)])
        print(f"  motion time median {np.median(mt):.3f}x")

    for peer, python in peers.items():
        if peer in peer_error:
            print(f"== {peer}: could not run ({peer_error[peer]})")
            continue
        mp = peer_rows[peer]
        how = (f"RRTConnect, range {args.mplib_range}, simplify" if peer == "mplib" else
               f"bidirectional RRT-Connect, step {args.mplib_range / 2}, goal bias 0.15, shortcut_path")
        print(f"== {peer} ({python}): {how}, {limits[peer]} s; ran in {peer_wall[peer]:.1f} s, in chunks of "
              f"{args.chunk} queries after ours")
        both, free = [], []
        for i, (world, state, q0, q1, held) in enumerate(queries):
            r = mp[i]
            if "path" not in r:
                continue
            path = np.array(r["path"])
            r["length"] = path_length(path)
            r["free"] = bool(certify_path(world, path, state))  # continuous: no contact anywhere
            r["sampled_free"] = all(world.edge_collision_free(a, b, state) for a, b in zip(path[:-1], path[1:]))
            r["depth"] = penetration(world, state, path)
            r["topp_free"] = bool(certify_path(world, np.array(r["topp"]), state)) if "topp" in r else None
            if ok[i]:
                both.append(i)
                if r["free"]:
                    free.append(i)
        solved = [r for r in mp if "path" in r]
        print(f"  solved {len(solved)}/{len(queries)}; its polyline collides (our certifier) in "
              f"{sum(not r['free'] for r in solved)} ({100 * np.mean([not r['free'] for r in solved]):.0f}%), "
              f"its TOPP samples in {sum(r['topp_free'] is False for r in solved)}; planning time median "
              f"{med([r['t'] for r in solved]) * 1e3:.1f} ms")
        print(f"  its polyline is free at our {queries[0][0].edge_step} rad samples (World.edge_collision_free) in "
              f"{sum(r['sampled_free'] for r in solved)}; deepest penetration along it (signed distance at 2 mrad "
              f"steps) median {med([r['depth'] for r in solved]) * 1e3:.1f} mm, max "
              f"{max((r['depth'] for r in solved), default=0.0) * 1e3:.1f} mm")
        print(f"  path length [rad]   : median {med([mp[i]['length'] for i in both]):.3f} over the {len(both)} "
              f"all three solved")
        for m in modes:
            for label, idx in (("all", both), (f"{peer}'s path free", free)):
                rr = np.array([rows[m][i]["length"] / mp[i]["length"] for i in idx])
                tt = np.array([rows[m][i]["t"] / mp[i]["t"] for i in idx])
                if len(rr):
                    print(f"== {m} / {peer}, {label} ({len(rr)} queries): paired length ratio median "
                          f"{np.median(rr):.3f}x  (mean {rr.mean():.3f}x, p25 {np.percentile(rr, 25):.3f}, "
                          f"p75 {np.percentile(rr, 75):.3f}); paired planning time ratio median {np.median(tt):.3f}x "
                          f"(p25 {np.percentile(tt, 25):.3f}, p75 {np.percentile(tt, 75):.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
