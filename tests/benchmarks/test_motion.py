"""benchmarks/motion.py: the queries and paths of a run are the same in one process and as Ray tasks."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("motion_benchmark", ROOT / "benchmarks" / "motion.py")
mb = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mb)


def test_ray_tasks_plan_the_paths_one_process_plans():
    import ray

    n, per_scene, modes = 4, 2, ["edge"]
    no_clock = 1e9  # success is then certification alone: the rows do not depend on the machine's load
    one = mb.run(mb.make_queries(n, 0, per_scene, True), modes, time_limit=no_clock, max_checks=5000, seed=0,
                 recheck=False)
    try:
        on_ray = mb.rows_on_ray(n, 0, per_scene, True, None, modes, no_clock, 5000, False, None)
    finally:
        ray.shutdown()
    keys = ("ok", "edges", "states", "before", "after", "direct", "held", "attempts")
    assert [tuple(r[k] for k in keys) for r in on_ray["edge"]] == [tuple(r[k] for k in keys) for r in one["edge"]]
    assert len(one["edge"]) == n and all(r["ok"] for r in one["edge"])
