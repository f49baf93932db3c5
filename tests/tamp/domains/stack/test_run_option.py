"""One stacking option with execution error (tamp/domains/stack/run_option.py): the error moves the
descent's end and what follows it, not the approach; a block off where the plan put it is drift."""
import numpy as np

from tamp.domains.stack import run_option


def _option(plan, kind):
    return tuple(s for s in plan.steps if s.action.kind == kind)


def test_the_error_moves_the_descent_end_and_the_lift_but_not_the_align(default_solve):
    problem, r = default_solve
    world = r.search.world
    pick = _option(r.plan, "pick")
    offset = np.array([0.01, -0.008, 0.1])
    real = run_option.noisy_steps(world, world.initial_state(), pick, offset)
    assert [s.label for s in real] == [s.label for s in pick]
    np.testing.assert_allclose(real[0].waypoints[-1], pick[0].waypoints[-1])  # align: as planned
    X_plan, X_real = world.fk(pick[1].waypoints[-1]), world.fk(real[1].waypoints[-1])
    np.testing.assert_allclose(X_real[:2, 3] - X_plan[:2, 3], offset[:2], atol=1e-6)
    turn = np.arctan2(X_real[1, 0], X_real[0, 0]) - np.arctan2(X_plan[1, 0], X_plan[0, 0])
    assert abs(turn - offset[2]) < 1e-6
    np.testing.assert_allclose(real[2].waypoints[0], real[1].waypoints[-1])  # the gripper closes where it is
    np.testing.assert_allclose(world.fk(real[3].waypoints[-1])[:2, 3], X_real[:2, 3], atol=1e-6)  # lifts from there
    assert all(s.trajectory is not None and s.trajectory.duration > 0 for s in real)


def test_a_block_moved_from_where_the_plan_put_it_is_drift(default_solve):
    _, r = default_solve
    world = r.search.world
    state = world.initial_state()
    assert run_option.state_drift(world, state, state) == ""
    name = next(iter(state.object_poses))
    poses = dict(state.object_poses)
    P = np.array(poses[name])
    P[0, 3] += 0.01
    poses[name] = P
    moved = type(state)(q=state.q, gripper=state.gripper, object_poses=poses)
    assert run_option.state_drift(world, state, moved).startswith(f"{name} rests 1.0 cm")
