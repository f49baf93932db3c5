"""Execution in physics (tamp/domains/stack/sim.py): a good plan stacks in Drake's simulator; the
same plan fails, with the reason named, when its support block is moved 3 cm, when the gripper
opens early, when an obstacle stands in the held block's way, when the held block is dragged along
the table or into a block it does not work on, and when a block is still moving after the settle; blocks far
from the plan, resting on a surface, are welded where they stand (and only those)."""
from dataclasses import replace

import numpy as np
import pytest

from tamp.domains.stack import sim, sim_build
from tamp.arm import time_parameterize
from tamp.geometry import pose_matrix
from tamp.plan import Plan
from tamp.types import ObstacleSpec

@pytest.fixture(scope="module")
def solved(default_solve):
    """The default scene's verified geometric plan: pick(yellow), place(yellow, on=green)."""
    problem, r = default_solve
    return problem, r.plan, r.search.world


def _support(plan: Plan) -> tuple[str, str]:
    place = next(s.action for s in plan.steps if s.action.kind == "place")
    return place.block, place.target


def _moved(problem, name, d):
    blocks = tuple(replace(b, position=tuple(np.add(b.position, d))) if b.name == name else b for b in problem.blocks)
    return replace(problem, blocks=blocks)


def test_a_good_plan_stacks_in_physics(solved):
    problem, plan, _ = solved
    res = sim.simulate(problem, plan, record=False)
    assert res.success, res.reason
    top, bottom = _support(plan)
    P, Q = res.final_poses[top], res.final_poses[bottom]
    assert np.linalg.norm(P[:2, 3] - Q[:2, 3]) < 0.01
    assert abs(P[2, 3] - Q[2, 3] - 0.05) < 0.005  # resting on it (a compliant contact: ~1 mm)
    assert plan.duration <= res.sim_time_s <= plan.duration + sim_build.SETTLE_S + 1e-6
    assert set(res.final_poses) == set(problem.block_names)


def test_support_moved_3cm_under_the_plan_topples(solved):
    problem, plan, _ = solved
    top, bottom = _support(plan)
    res = sim.simulate(_moved(problem, bottom, (0.03, 0.0, 0.0)), plan, record=False)
    assert not res.success
    assert f"{top} toppled off {bottom}" in res.reason, res.reason


def test_gripper_opening_early_drops_the_block(solved):
    problem, plan, _ = solved
    top, _ = _support(plan)
    steps = list(plan.steps)
    lift = next(i for i, s in enumerate(steps) if s.label.endswith(":lift"))
    steps[lift] = replace(steps[lift], gripper=0.085)  # open while lifting
    res = sim.simulate(problem, replace(plan, steps=tuple(steps)), record=False)
    assert not res.success
    assert f"block {top} slipped from the gripper" in res.reason and "lift" in res.reason, res.reason


def test_held_block_driven_into_an_obstacle_names_the_contact(solved):
    problem, plan, _ = solved
    top, bottom = _support(plan)
    # the support block taken away and a 7 cm obstacle standing where it was: the plan, unchanged,
    # lowers the held block (its bottom to ~6 cm) into the obstacle, the fingertips (7.5 cm) just clear
    B = problem.block(bottom)
    plinth = ObstacleSpec("plinth", (B.size, B.size, 0.07), (B.position[0], B.position[1], 0.035), B.yaw)
    edited = replace(_moved(problem, bottom, (0.25, -0.25, 0.0)), obstacles=problem.obstacles + (plinth,))
    res = sim.simulate(edited, plan, record=False)
    assert not res.success
    assert f"{top} (held) touched the plinth" in res.reason and "add_to_stack" in res.reason, res.reason


def _dragged(plan: Plan, world, d: tuple[float, float], dz: float) -> Plan:
    """The plan up to the grasp, then its place's first step replaced by a straight move of the held block
    by d (x, y in m) at the grasp height + dz: the block dragged along (or just above) the table."""
    steps = list(plan.steps)
    close = next(i for i, s in enumerate(steps) if s.label.endswith(":close_gripper"))
    place = next(s for s in steps if s.action.kind == "place")
    q = steps[close].waypoints[-1]
    X0, path = world.fk(q), [q]
    for k in range(1, 17):
        X = np.array(X0)
        X[:2, 3] += np.asarray(d) * k / 16
        X[2, 3] += dz
        q = min(world.ik(X, q_near=q), key=lambda s: np.linalg.norm(s - q))
        path.append(q)
    robot = world.robot_description
    timing = time_parameterize(np.array(path), robot.max_velocity, robot.max_acceleration)
    drag = replace(place, waypoints=np.array(path), trajectory=timing)
    return replace(plan, steps=tuple(steps[:close + 1]) + (drag,))


def test_a_held_block_dragged_along_the_table_is_named(solved):
    """Pressed 4 mm into the table and moved 8 cm: before, only "the goal does not hold" was said."""
    problem, plan, world = solved
    top, _ = _support(plan)
    res = sim.simulate(problem, _dragged(plan, world, (0.0, 0.08), -0.004), record=False)
    assert not res.success
    assert res.reason.startswith(f"{top} (held) touched the table (") and "during place(on=" in res.reason, res.reason
    assert res.max_contact_n > sim_build.CONTACT_LIMIT_N


def test_a_held_block_pushed_into_a_block_it_does_not_work_on_is_named(solved):
    """1 cm above the table, into a block standing in its way (the fingers trail): before, that block
    was reported only because it ended more than 2 cm from where it stood."""
    problem, plan, world = solved
    top, bottom = _support(plan)
    held = problem.block(top)
    other = next(b for b in problem.blocks if b.name not in (top, bottom))
    ahead = (held.position[0] + 0.088, held.position[1], other.position[2])
    edited = replace(problem, blocks=tuple(replace(b, position=ahead) if b.name == other.name else b
                                           for b in problem.blocks))
    res = sim.simulate(edited, _dragged(plan, world, (0.08, 0.0), 0.01), record=False)
    assert not res.success
    assert res.reason.startswith(f"{top} (held) touched {other.name} ("), res.reason


def test_a_block_still_moving_after_the_settle_fails_the_run(solved):
    """A block standing half off the table's edge tips and falls during the plan: the scene never comes to rest."""
    problem, plan, _ = solved
    top, bottom = _support(plan)
    other = next(b for b in problem.blocks if b.name not in (top, bottom))
    edge_y = problem.table.center_xy[1] + problem.table.size[1] / 2
    edited = replace(problem, blocks=tuple(replace(b, position=(b.position[0], edge_y + 0.01, b.position[2]))
                                           if b.name == other.name else b for b in problem.blocks))
    res = sim.simulate(edited, plan, record=False)
    assert not res.success
    assert res.reason.startswith(f"{other.name} is still moving after the {sim_build.SETTLE_S:g} s settle ("), res.reason


def test_contact_and_slip_are_checked_after_every_simulator_step(solved):
    problem, plan, _ = solved
    run = sim._Run(problem, plan, None, sim_build.TIME_STEP, sim_build.SETTLE_S, record=True)
    assert not run.run_steps()
    assert run.checks >= plan.duration / sim_build.TIME_STEP - 1  # every 4 ms step, not every 20 ms
    gaps = np.diff([t for t, _ in run.frames])
    assert gaps.min() >= sim_build.FRAME_DT - sim_build.TIME_STEP - 1e-9  # while the recording keeps its 20 ms frames


def test_an_empty_plan_settles_the_scene_and_is_judged_like_any_other(solved):
    """A goal that holds from the start gives a plan of no steps: physics runs the settle alone (here the
    default scene's goal does not hold, and the verdict says so; the blocks stay where they stood)."""
    problem, _, world = solved
    start = world.initial_state()
    res = sim.simulate(problem, Plan((), ()), start)
    assert not res.success and res.reason == "the goal does not hold in physics"
    assert set(res.final_poses) == set(problem.block_names)
    for name, pose in res.final_poses.items():
        assert np.linalg.norm(pose[:3, 3] - start.object_poses[name][:3, 3]) < 0.005
    assert res.sim_time_s > 0  # the settle ran


def test_the_settle_runs_physics_a_block_let_go_above_the_table_comes_to_rest_on_it(solved):
    """A block 4 mm above its rest falls onto the table in the settle (a settle skipped leaves it in the air)."""
    problem, _, world = solved
    start = world.initial_state()
    name = problem.block_names[0]
    raised = {n: np.array(X) for n, X in start.object_poses.items()}
    raised[name][2, 3] += 0.004
    res = sim.simulate(problem, Plan((), ()), replace(start, object_poses=raised))
    assert abs(res.final_poses[name][2, 3] - start.object_poses[name][2, 3]) < 0.0015


def test_a_tall_box_held_at_its_top_is_in_the_grasp():
    """The simulator's grasp check measures from where the grasp holds a block: a box 10 cm tall is held at
    its top, its centre 2.75 cm below the TCP (contact.grasp_dz), which is in the grasp; a cube there is not."""
    from tamp.domains.stack.problem import parse_stack
    from tamp.domains.stack.sim import grasp_offset
    from tamp.domains.stack.sim_build import GRASP_OFF_M
    from tests.tamp.domains.stack.test_blocksworld import BLOCKER, world

    p = parse_stack(world([{"name": "box", "size": BLOCKER, "on": "table_nx", "position": [-0.5, 0.0]},
                           {"name": "cube", "size": 0.045, "on": "table_nx", "position": [-0.5, 0.2]}],
                          {"on": [["cube", "table_py"]]}), "<w>", 0)
    below = np.eye(4)
    below[2, 3] = 0.0275  # the tool frame's z points down, along the approach
    assert grasp_offset(p, "box", below) < 1e-9 < GRASP_OFF_M < grasp_offset(p, "cube", below)


def test_only_far_blocks_resting_on_a_surface_are_welded_as_bystanders(solved):
    """The default plan names two blocks; of the others, a block far from them and from every tool goal, resting
    on the table, is welded where it stands. One over the table's edge, one tilted, or one near the plan stays free."""
    problem, plan, _ = solved
    top, bottom = _support(plan)
    others = [b for b in problem.blocks if b.name not in (top, bottom)]
    poses = {b.name: pose_matrix(b.position, b.yaw) for b in problem.blocks}
    goals = np.array([s.goal[:2, 3] for s in plan.steps] + [poses[top][:2, 3], poses[bottom][:2, 3]])
    far = lambda X: np.linalg.norm(goals - X[:2, 3], axis=1).min() >= sim_build.BYSTANDER_M  # noqa: E731
    welded = sim_build.bystanders(problem, plan, poses)
    assert welded == {n for n in poses if n not in (top, bottom) and far(poses[n])}
    assert top not in welded and bottom not in welded
    # a block put 0.4 m to the side of the plan's goals, on the table, is a bystander ...
    name = others[0].name
    spot = np.array(poses[name])
    spot[:2, 3] = goals[:, :2].mean(axis=0) + [0.0, 0.4]
    assert problem.table.top_z == pytest.approx(spot[2, 3] - others[0].height / 2)
    assert name in sim_build.bystanders(problem, plan, {**poses, name: spot})
    # ... unless it stands over the table's edge, is tilted, or comes near a goal
    edge = np.array(spot)
    edge[1, 3] = problem.table.center_xy[1] + problem.table.size[1] / 2
    tilted = spot @ np.array([[1, 0, 0, 0], [0, np.cos(0.1), -np.sin(0.1), 0], [0, np.sin(0.1), np.cos(0.1), 0],
                              [0, 0, 0, 1]])
    close = np.array(spot)
    close[:2, 3] = goals[0] + [sim_build.BYSTANDER_M / 2, 0.0]
    for X in (edge, tilted, close):
        assert name not in sim_build.bystanders(problem, plan, {**poses, name: X})


def test_a_welded_bystander_stays_put_and_the_plan_still_stacks(solved):
    """A block moved 0.4 m to the side is welded there: the good plan still stacks, and the block ends where it stood."""
    problem, plan, _ = solved
    top, bottom = _support(plan)
    other = next(b for b in problem.blocks if b.name not in (top, bottom))
    goals = np.array([s.goal[:2, 3] for s in plan.steps])
    xy = goals.mean(axis=0) + [0.0, 0.4]
    edited = replace(problem, blocks=tuple(replace(b, position=(xy[0], xy[1], b.position[2])) if b.name == other.name
                                           else b for b in problem.blocks))
    poses = {b.name: pose_matrix(b.position, b.yaw) for b in edited.blocks}
    assert other.name in sim_build.bystanders(edited, plan, poses)
    res = sim.simulate(edited, plan, record=False)
    assert res.success, res.reason
    assert np.allclose(res.final_poses[other.name], poses[other.name], atol=1e-6)


def test_the_simulated_arm_tracks_the_plan_within_a_millimetre(solved):
    """The joint PD is fed the plan one simulator step ahead (the discrete plant reads its input at a step's
    start): the tool follows the planned path within 1 mm through every step, where a step's lag (joint speed x
    4 ms) left it several mm behind in a transfer."""
    problem, plan, world = solved
    res = sim.simulate(problem, plan, record=True)
    assert res.success, res.reason
    arm, _, _, t_end = sim_build.timeline(plan, np.asarray(problem.start_q, float), problem.start_gripper, {}, 0.085)
    errors = [np.linalg.norm(world.fk(s.q)[:3, 3] - world.fk(arm.value(t).ravel())[:3, 3])
              for t, s in res.frames if 0.0 < t <= t_end]
    assert len(errors) > 50
    assert max(errors) < 0.001, f"tool {1000 * max(errors):.1f} mm off the plan"


class _Diverging:
    """Drake's simulator, except that AdvanceTo past `after` s raises SAP's convergence failure at the time steps
    in `fails` (the time step of the run's plant, as Drake steps it); every other call goes to the simulator."""

    def __init__(self, run, fails: set, after: float = 0.5, seen: list | None = None) -> None:
        self.run, self.sim, self.fails, self.after = run, run.simulator, fails, after
        self.time_step = run.sim.plant.time_step()  # the plant's, not the run's record of it
        if seen is not None:
            seen.append(self.time_step)

    def AdvanceTo(self, t):
        if self.time_step in self.fails and t > self.after:
            raise RuntimeError(f"The SAP solver failed to converge at simulation time = {t:.3f}.")
        return self.sim.AdvanceTo(t)

    def __getattr__(self, name):
        return getattr(self.sim, name)


def _diverge(monkeypatch, fails: set, seen: list) -> None:
    init = sim._Run.__init__

    def patched(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.simulator = _Diverging(self, fails, seen=seen)
    monkeypatch.setattr(sim._Run, "__init__", patched)


def test_a_run_whose_contact_solver_fails_is_repeated_at_half_the_time_step(solved, monkeypatch):
    """SAP may fail to converge on a step (a RuntimeError out of AdvanceTo): the run is repeated at half the time
    step, whose verdict stands (here the good plan's: it stacks)."""
    problem, plan, _ = solved
    seen: list = []
    _diverge(monkeypatch, {sim_build.TIME_STEP}, seen)
    res = sim.simulate(problem, plan, record=False)
    assert seen == [sim_build.TIME_STEP, sim_build.TIME_STEP / 2]
    assert res.success, res.reason


def test_an_option_run_whose_contact_solver_fails_is_repeated_at_half_the_time_step_and_its_outcome_stands(solved,
                                                                                                         monkeypatch):
    """simulate_option, as simulate: one divergence, then the option runs at half the step and its state is the
    finer run's (the pick holds its block)."""
    problem, plan, world = solved
    seen: list = []
    _diverge(monkeypatch, {sim_build.TIME_STEP}, seen)
    first = Plan(plan.options[:1], tuple(s for s in plan.steps if s.action == plan.options[0]))
    run = sim.simulate_option(problem, first, world.initial_state(), record=False)
    assert seen == [sim_build.TIME_STEP, sim_build.TIME_STEP / 2]
    assert run.reason == "" and run.state.held == plan.options[0].block


def test_the_settle_ends_once_every_block_is_at_rest(solved):
    """A scene at rest settles for the least time (SETTLE_MIN_S), not the whole SETTLE_S."""
    problem, _, world = solved
    res = sim.simulate(problem, Plan((), ()), world.initial_state(), record=False)
    assert sim_build.SETTLE_MIN_S - 0.05 <= res.sim_time_s <= sim_build.SETTLE_MIN_S + 0.6 < sim_build.SETTLE_S


def test_a_run_whose_contact_solver_fails_again_is_not_verified_and_says_where(solved, monkeypatch):
    """Failing at half the step too, the plan is not verified, the reason naming the time, the sub-action and the
    step; the closed loop's option run says its outcome is unknown and still returns the state where it failed."""
    problem, plan, world = solved
    seen: list = []
    _diverge(monkeypatch, {sim_build.TIME_STEP, sim_build.TIME_STEP / 2}, seen)
    res = sim.simulate(problem, plan, record=False)
    assert seen == [sim_build.TIME_STEP, sim_build.TIME_STEP / 2] and not res.success
    assert "contact solver (SAP) failed to converge at t=0.5" in res.reason and "2 ms time step" in res.reason
    assert res.reason.endswith("the plan is not verified") and 0.5 <= res.sim_time_s < 0.6
    first = Plan(plan.options[:1], tuple(s for s in plan.steps if s.action == plan.options[0]))
    run = sim.simulate_option(problem, first, world.initial_state(), record=False)
    assert "failed to converge" in run.reason and run.reason.endswith("the option's outcome is unknown")
    assert set(run.state.object_poses) == set(problem.block_names)


class _Broken(_Diverging):
    def AdvanceTo(self, t):
        raise RuntimeError("something else")


def test_another_simulator_error_is_not_taken_for_a_verdict(solved, monkeypatch):
    problem, plan, _ = solved
    init = sim._Run.__init__

    def broken(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.simulator = _Broken(self, set())
    monkeypatch.setattr(sim._Run, "__init__", broken)
    with pytest.raises(RuntimeError, match="something else"):
        sim.simulate(problem, plan, record=False)
