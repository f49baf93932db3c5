"""benchmarks/physics_fast.py: the variants made to fail, and the report that compares the two verdicts."""
import importlib.util
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("physics_fast", ROOT / "benchmarks" / "physics_fast.py")
pf = importlib.util.module_from_spec(spec)
spec.loader.exec_module(pf)


def test_each_variant_changes_what_it_names_and_nothing_else():
    from tamp.registry import domain_of

    job = {"source": "stack_obstacle", "seed": 0}
    problem = pf.load(job)
    plan = pf.plan_for(job, problem, 60.0)
    world = domain_of(problem).make_world(problem)
    start = world.initial_state()
    state, same = pf.variant(world, problem, plan, "as_planned")
    assert same is plan and state.same_scene(start)
    _, place = pf.first_step(plan, "place")
    state, _ = pf.variant(world, problem, plan, "support_moved")
    moved = state.object_poses[place.action.target][:3, 3] - start.object_poses[place.action.target][:3, 3]
    assert np.allclose(moved, [pf.SUPPORT_SHIFT_M, 0, 0])
    _, pick = pf.first_step(plan, "pick")
    state, _ = pf.variant(world, problem, plan, "block_nudged")
    assert np.allclose(state.object_poses[pick.action.block][:3, 3] - start.object_poses[pick.action.block][:3, 3],
                       [0, pf.NUDGE_M, 0])
    _, raised = pf.variant(world, problem, plan, "release_raised")
    assert len(raised.steps) == len(plan.steps) + 1
    i, _ = pf.first_step(plan, "place", "add_to_stack")
    head, tail = raised.steps[i], raised.steps[i + 1]
    assert tail.label.endswith(":open_gripper") and tail.gripper > head.gripper  # the fingers open on the way down
    drop = world.fk(head.trajectory.q[-1])[2, 3] - world.fk(tail.trajectory.q[-1])[2, 3]
    assert drop >= pf.RELEASE_RISE_M - 1e-9
    assert np.isclose(head.trajectory.duration + tail.trajectory.duration, plan.steps[i].trajectory.duration)


def test_the_report_fails_when_a_verdict_differs(tmp_path, capsys):
    same = {"key": "a::0", "variant": "as_planned", "full": {"success": True, "reason": "", "wall_s": 2.0},
            "fast": {"success": True, "reason": "", "wall_s": 1.0}}
    rows = tmp_path / "rows.jsonl"
    rows.write_text(json.dumps(same) + "\n")
    assert pf.main(["--rows", str(rows), "--report"]) == 0
    assert "median 0.50" in capsys.readouterr().out
    other = {**same, "key": "b::0", "fast": {"success": False, "reason": "red toppled", "wall_s": 1.0}}
    rows.write_text(json.dumps(same) + "\n" + json.dumps(other) + "\n")
    assert pf.main(["--rows", str(rows), "--report"]) == 1
    assert "DIFFERENT: b::0 as_planned" in capsys.readouterr().out
