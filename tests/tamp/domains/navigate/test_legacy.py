"""The base's q is (x, y, yaw); what was saved when it held six numbers (x, y, 0, 0, 0, yaw) still loads, through
the domain's one migration place (task.migrate_q): a plan file and a dataset written by that code (data/: a plan of
problems/navigate.yaml at seed 7, `tamp.solve --seed 7 --sampler geometric --json --scene-out`, and a one-trial
dataset, `tamp.datagen problems/navigate.yaml --trials 1 --seed 3 --shard-size 1`)."""
import json
from pathlib import Path

import numpy as np
import pytest

from tamp.datagen.store import open_dataset, stored_q, stored_states
from tamp.domains.navigate.task import BASE_JOINTS, migrate_q
from tamp.domains.navigate.world import NavWorld
from tamp.problem import load_problem
from tamp.registry import get_domain
from tamp.solver import solve
from tamp.verify import main as verify_main, plan_from_json

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).resolve().parents[4]
LEGACY_END = (1.276257043117354, 1.5844147192027842, 1.934948524007532)  # where the saved plan's base ends


def test_a_navigation_state_has_three_joints_and_so_has_every_plan_row(nav_world, nav_problem):
    s = nav_world.initial_state()
    assert s.joints == BASE_JOINTS == ("x", "y", "yaw") and s.q.shape == (3,)
    assert np.array_equal(s.q, nav_problem.start_pose)
    r = solve(nav_problem, "geometric", seed=0, verify="kinematic")
    assert r.success and all(st.trajectory.q.shape[1] == st.trajectory.qd.shape[1] == 3 for st in r.plan.steps)
    assert r.frames[-1][1].q.shape == (3,)
    with pytest.raises(ValueError, match=r"\(x, y, yaw\), got 6 numbers"):
        nav_world.collision_free(np.array([-2.0, 0.0, 0.0, 0.0, 0.0, 0.0]))  # unmigrated: refused, never misread


def test_migrate_q_keeps_x_y_and_yaw_of_six_numbers_and_refuses_what_is_no_stored_base_pose():
    assert get_domain("navigate").migrate_q is migrate_q and get_domain("stack").migrate_q is None
    assert np.array_equal(migrate_q([1.0, -2.0, 0.0, 0.0, 0.0, 0.5]), [1.0, -2.0, 0.5])
    rows = np.array([[1.0, 2.0, 0.0, 0.0, 0.0, 3.0], [4.0, 5.0, 0.0, -0.0, 0.0, -6.0]])
    assert np.array_equal(migrate_q(rows), [[1.0, 2.0, 3.0], [4.0, 5.0, -6.0]])
    assert np.array_equal(migrate_q([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])  # today's: as it is
    with pytest.raises(ValueError, match="got 4"):
        migrate_q([1.0, 2.0, 3.0, 4.0])
    with pytest.raises(ValueError, match="not a stored base pose"):
        migrate_q([1.0, 2.0, 0.3, 0.0, 0.0, 0.5])


def test_a_legacy_plan_file_loads_with_the_same_base_poses_and_verifies(capsys):
    doc = json.loads((DATA / "legacy_plan.json").read_text())
    saved = [np.array(item["trajectory"]["q"]) for item in doc["plan"]]
    assert all(q.shape[1] == 6 and not q[:, 2:5].any() for q in saved)  # written when q held six numbers
    problem = load_problem(DATA / "legacy_scene.yaml", seed=7)
    plan = plan_from_json(doc, problem, 3)
    for step, q, item in zip(plan.steps, saved, doc["plan"]):
        assert np.array_equal(step.trajectory.q, q[:, [0, 1, 5]])
        assert np.array_equal(step.trajectory.qd, np.array(item["trajectory"]["qd"])[:, [0, 1, 5]])
    assert np.array_equal(plan.steps[-1].trajectory.q[-1], LEGACY_END)
    # today's code plans the same drives on the same scene and seed
    again = solve(problem, "geometric", seed=7, verify="kinematic")
    assert [s.label for s in again.plan.steps] == [s.label for s in plan.steps]
    assert all(np.allclose(a.trajectory.q, b.trajectory.q, atol=1e-12, rtol=0)
               and np.allclose(a.trajectory.t, b.trajectory.t, atol=1e-12, rtol=0)
               for a, b in zip(again.plan.steps, plan.steps))
    args = [str(DATA / "legacy_scene.yaml"), str(DATA / "legacy_plan.json")]
    assert verify_main(args + ["--verify", "kinematic"]) == 0
    assert "VERIFIED (kinematic): 2 steps" in capsys.readouterr().out


def test_a_legacy_plan_file_verifies_in_physics_as_when_it_was_saved(tmp_path, capsys):
    doc = json.loads((DATA / "legacy_plan.json").read_text())
    out = tmp_path / "v.json"
    assert verify_main([str(DATA / "legacy_scene.yaml"), str(DATA / "legacy_plan.json"), "--json", str(out)]) == 0
    assert "VERIFIED (physics)" in capsys.readouterr().out
    record = json.loads(out.read_text())["verification"]
    assert record["sim_time_s"] == doc["verification"]["sim_time_s"]
    assert record["final_object_poses"] == doc["verification"]["final_object_poses"]


def test_a_legacy_plan_row_that_is_no_base_pose_is_bad_input(tmp_path):
    from tamp.cli import UserError

    doc = json.loads((DATA / "legacy_plan.json").read_text())
    doc["plan"][0]["trajectory"]["q"][3][2] = 0.1  # a z: not the six numbers a base pose was stored as
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(UserError, match=r"plan\[0\]: trajectory q: .*not a stored base pose"):
        verify_main([str(DATA / "legacy_scene.yaml"), str(tmp_path / "bad.json"), "--verify", "kinematic"])


def test_a_legacy_dataset_row_loads_as_the_same_base_pose_and_observes_as_it_was_stored():
    import h5py

    ds = open_dataset(DATA / "legacy_dataset")
    assert ds.manifest["domain"] == "navigate"
    with h5py.File(ds.shards[0], "r") as f:
        raw, ee, images, seed = f["state/q"][:], f["obs/ee_pose"][:], f["obs/image"][:], int(f["trials/seed"][0])
        assert raw.shape == (3, 6) and stored_q(ds, f).shape == (3, 3)
    states = stored_states(ds, ds.shards[0])
    assert len(states) == 3 and all(s.q.shape == (3,) for s in states)
    assert np.array_equal(np.array([s.q for s in states]), raw[:, [0, 1, 5]])
    assert np.allclose(states[0].q, [-3.05118577, 3.39793953, 0.50033602], atol=1e-8)
    assert set(states[0].object_poses) == {"barrel", "barricade", "pylon", "block"} and states[0].held is None
    world = NavWorld(load_problem(ROOT / "problems" / "navigate.yaml", seed=seed))
    for s, e, image in zip(states, ee, images):
        obs = world.observe(world.initial_state().with_q(s.q))
        assert np.allclose(obs.ee_pose, e, atol=1e-6)  # the six numbers the network was trained on
        assert np.abs(obs.image.astype(int) - image.astype(int)).mean() < 0.5
