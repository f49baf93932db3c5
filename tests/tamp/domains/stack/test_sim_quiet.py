"""sim_quiet: which blocks rest locked through a step, and the fast path's guard in the simulator."""
import numpy as np
import pytest

from tamp.domains.stack import sim
from tamp.domains.stack.sim_quiet import lockable
from tamp.geometry import pose_matrix
from tamp.problem import problem_from_dict

SCENE = {
    "name": "quiet",
    "robot": {"start_q": [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]},
    "blocks": [{"name": "red", "position": [-0.46, 0.12]}, {"name": "blue", "position": [-0.46, 0.0]},
               {"name": "green", "position": [-0.35, -0.2]}],
    "goal": {"on": ["red", "blue"]},
}


@pytest.fixture(scope="module")
def problem():
    return problem_from_dict(SCENE, source="quiet")


def resting(problem) -> dict:
    return {b.name: pose_matrix(b.position, b.yaw) for b in problem.blocks}


def test_blocks_at_rest_on_the_table_are_lockable_but_not_the_ones_kept_free_moving_or_touched(problem):
    poses = resting(problem)
    still = {n: (0.0, 0.0) for n in poses}
    assert lockable(problem, poses, still, set(), {}) == {"red", "blue", "green"}
    assert lockable(problem, poses, still, {"red"}, {}) == {"blue", "green"}
    assert lockable(problem, poses, {**still, "green": (0.0005, 0.0)}, set(), {}) == {"red", "blue"}
    assert lockable(problem, poses, still, set(), {"blue": {"arm"}}) == {"red", "green"}


def test_a_block_on_a_block_is_lockable_only_centred_on_a_locked_one(problem):
    poses = resting(problem)
    on_top = poses["blue"].copy()
    on_top[2, 3] += 0.05
    still = {n: (0.0, 0.0) for n in poses}
    assert "red" in lockable(problem, {**poses, "red": on_top}, still, set(), {})
    assert "red" not in lockable(problem, {**poses, "red": on_top}, still, {"blue"}, {})  # its support is free
    over_edge = on_top.copy()
    over_edge[0, 3] += 0.024  # its centre 1 mm inside blue's top face: inside, but not by the 5 mm margin
    assert "red" not in lockable(problem, {**poses, "red": over_edge}, still, set(), {})
    tilted = on_top.copy()
    tilted[:3, :3] = np.array([[1, 0, 0], [0, np.cos(0.1), -np.sin(0.1)], [0, np.sin(0.1), np.cos(0.1)]])
    assert "red" not in lockable(problem, {**poses, "red": tilted}, still, set(), {})


def test_touching_a_free_block_frees_a_locked_block_and_what_stands_on_it(problem):
    poses = resting(problem)
    on_top = poses["blue"].copy()
    on_top[2, 3] += 0.05
    still = {n: (0.0, 0.0) for n in poses}
    touching = {"blue": {"green"}, "green": {"blue"}}
    assert lockable(problem, {**poses, "red": on_top}, still, set(), touching) == {"red", "blue", "green"}
    sliding = {**still, "green": (0.05, 0.0)}  # green moves against blue: blue is free, and red on it
    assert lockable(problem, {**poses, "red": on_top}, sliding, set(), touching) == set()


@pytest.fixture(scope="module")
def stack_plan():
    from tamp.problem import load_problem
    from tamp.solver import solve

    p = load_problem("stack_obstacle")
    return p, solve(p, "geometric", seed=0, verify="kinematic").plan


def test_the_fast_path_locks_blocks_and_gives_the_full_runs_verdict(stack_plan):
    p, plan = stack_plan
    full = sim.simulate(p, plan, record=False, fast=False)
    fast = sim.simulate(p, plan, record=False, fast=True)
    assert full.success and fast.success
    for name, P in full.final_poses.items():
        assert np.allclose(P[:3, 3], fast.final_poses[name][:3, 3], atol=5e-3)  # mm: the solver's tolerance, amplified by the release
    run = sim._Run(p, plan, None, sim.TIME_STEP, sim.SETTLE_S, False, fast=True)
    assert run.run_steps() == "" and run.locked_steps > 0.5 * run.checks and run.reruns == 0


def test_a_locked_block_the_fingers_touch_sends_the_step_back_to_run_with_every_block_free(stack_plan, monkeypatch):
    """Lock every block in every step, the picked one too (a lock the premise does not allow): the fingers
    touch it, so each step that touches a block runs again from its start with every block free, and the
    verdict is the full run's."""
    p, plan = stack_plan
    monkeypatch.setattr(sim._Run, "quiet_blocks", lambda self, keep: {n for n in self.sim.blocks
                                                                       if n not in self.sim.frozen})
    run = sim._Run(p, plan, None, sim.TIME_STEP, sim.SETTLE_S, False, fast=True)
    assert run.run_steps() == ""
    assert run.reruns >= 2  # at least the grasp and the place
    run.settle(sim.SETTLE_S)
    full = sim.simulate(p, plan, record=False, fast=False)
    _, poses = run.read()
    for name, P in full.final_poses.items():
        assert np.allclose(P[:3, 3], poses[name][:3, 3], atol=5e-3)  # mm: the solver's tolerance, amplified by the release
