"""The stacking execution check: a verified plan succeeds, and each way a plan can fail is caught
and named (a broken step, joint limits, contact, a block carried too high, the episode clock,
grasp and release rules, a goal that does not hold, an arm not back clear)."""
from dataclasses import replace

import numpy as np
import pytest

from tamp.domains.stack.execute import execute
from tamp.domains.stack.options import MAX_BLOCK_Z
from tamp.domains.stack.samplers import top_down
from tamp.motion import Trajectory
from tamp.plan import Plan

@pytest.fixture(scope="module")
def solved(default_solve):
    """A verified geometric plan of the default scene, its world and start state."""
    _, r = default_solve
    world = r.search.world
    return world, world.initial_state(), r.plan


def _index(plan: Plan, sub: str) -> int:
    return next(i for i, s in enumerate(plan.steps) if s.label.endswith(":" + sub))


def _with_trajectory(plan: Plan, i: int, q: np.ndarray) -> Plan:
    """The plan with step i moving through the joint samples q (evenly timed, 0.05 s apart)."""
    q = np.asarray(q, float)
    t = np.arange(len(q)) * 0.05
    steps = list(plan.steps)
    steps[i] = replace(steps[i], trajectory=Trajectory(t, q, np.zeros_like(q)))
    return Plan(plan.options, tuple(steps))


def _truncated(plan: Plan, n: int) -> Plan:
    return Plan(plan.options, plan.steps[:n])


def test_the_verified_plan_succeeds(solved):
    world, start, plan = solved
    r = execute(world, start, plan)
    assert r.success and r.reason == "" and r.steps_done == len(plan.steps)


def test_a_step_that_starts_away_from_the_arm_is_a_broken_plan(solved):
    world, start, plan = solved
    q = plan.steps[0].trajectory.q.copy()
    q[0, 0] += 0.1
    r = execute(world, start, _with_trajectory(plan, 0, q))
    assert not r.success and r.reason.endswith("starts away from where the arm is (a broken plan)")


def test_leaving_the_joint_limits_fails(solved):
    world, start, plan = solved
    q = plan.steps[0].trajectory.q.copy()
    beyond = q[-1].copy()
    beyond[2] = 3.5  # the elbow past its +-pi limit
    q = np.vstack([q, beyond])
    r = execute(world, start, _with_trajectory(plan, 0, q))
    assert not r.success and r.reason.startswith("joint limit at t=")


def test_moving_into_the_scene_fails_naming_what_was_touched(solved):
    world, start, plan = solved
    q0 = plan.steps[0].trajectory.q[0]
    X = world.fk(q0).copy()
    X[2, 3] = -0.05  # the tool 5 cm inside the table
    below = min(world.ik(X, q_near=q0), key=lambda s: np.linalg.norm(s - q0))
    r = execute(world, start, _with_trajectory(plan, 0, np.linspace(q0, below, 40)))
    assert not r.success and r.reason.startswith("contact with ")
    assert r.reason.split()[2] in {"table", "obstacle"}  # names what it touched (the obstacle is on the way)


def test_a_certified_step_is_not_checked_for_contact_again_in_its_own_scene_but_is_in_another(solved, monkeypatch):
    world, start, plan = solved
    moving = [s for s in plan.steps if s.trajectory.method != "hold"]
    assert moving and all(s.trajectory.certified_in is not None for s in moving)  # certified as they were timed
    calls = []
    for name in ("edge_collision_free", "step_collision_free"):
        check = getattr(world, name)
        monkeypatch.setattr(world, name, lambda *a, check=check: calls.append(a) or check(*a))
    assert execute(world, start, plan).success and calls == []
    # the same plan from a scene with a block where the first step's tool passes: checked, and it fails
    X = np.eye(4)
    X[:3, 3] = world.fk(plan.steps[0].trajectory.q[len(plan.steps[0].trajectory.q) // 2])[:3, 3]
    name = sorted(start.object_poses)[0]
    moved = replace(start, object_poses={**start.object_poses, name: X}, _cache={})
    r = execute(world, moved, plan)
    assert calls and not r.success and r.reason.startswith(f"contact with {name}")


def test_a_scene_is_the_same_whatever_the_arm_does_and_differs_when_an_object_moves(solved):
    _, start, _ = solved
    name = sorted(start.object_poses)[0]
    assert start.same_scene(start.with_q(start.q + 0.1, gripper=0.01))
    X = np.array(start.object_poses[name])
    X[0, 3] += 1e-9
    assert not start.same_scene(replace(start, object_poses={**start.object_poses, name: X}, _cache={}))
    held = start.grasped(name, np.eye(4))
    assert not start.same_scene(held) and held.same_scene(held.with_q(start.q))
    turned = np.eye(4)
    turned[:2, :2] = [[0.0, -1.0], [1.0, 0.0]]
    assert not held.same_scene(start.grasped(name, turned))


def test_carrying_a_block_above_the_height_limit_fails(solved):
    world, start, plan = solved
    i = _index(plan, "lift")  # the first step with a block in the fingers
    q0 = plan.steps[i].trajectory.q[0]
    X = world.fk(q0).copy()
    yaw, qs = np.arctan2(X[1, 0], X[0, 0]), [q0]
    for z in np.linspace(X[2, 3], MAX_BLOCK_Z + 0.03, 80)[1:]:  # straight up, IK sample by sample
        qs.append(min(world.ik(top_down([X[0, 3], X[1, 3], z], yaw), q_near=qs[-1]),
                      key=lambda s: np.linalg.norm(s - qs[-1])))
    r = execute(world, start, _with_trajectory(plan, i, np.array(qs)))
    assert not r.success and f"carried above {MAX_BLOCK_Z} m during" in r.reason


def test_the_episode_clock_runs_out(solved):
    world, start, plan = solved
    r = execute(world, start, plan, time_limit_s=0.5)
    assert not r.success and r.reason.startswith("time out: ") and r.reason.endswith("> 0 s")


def test_closing_the_gripper_away_from_the_block_misses_it(solved):
    world, start, plan = solved
    i = _index(plan, "close_gripper")
    r = execute(world, start, Plan(plan.options, (plan.steps[i],)))  # closes where the arm starts
    assert not r.success and r.reason.startswith(plan.steps[i].label + ": ") and r.steps_done == 0


def test_opening_an_empty_gripper_releases_nothing(solved):
    world, start, plan = solved
    i = _index(plan, "open_gripper")
    r = execute(world, start, Plan(plan.options, (plan.steps[i],)))
    assert not r.success and r.reason == f"{plan.steps[i].label}: nothing to release"


def test_a_plan_that_stops_after_the_pick_does_not_reach_the_goal(solved):
    world, start, plan = solved
    r = execute(world, start, _truncated(plan, _index(plan, "lift") + 1))
    assert not r.success and r.reason == "plan executed but the goal does not hold"


def test_a_plan_that_stops_before_done_leaves_the_arm_too_close(solved):
    world, start, plan = solved
    r = execute(world, start, _truncated(plan, _index(plan, "done")))
    assert not r.success and r.reason == "goal holds but the arm is not back clear of the blocks"


def test_boxes_overlap_is_a_separating_axis_test():
    from tamp.domains.stack.execute import boxes_overlap
    from tamp.geometry import pose_matrix
    h = np.full(3, 0.025)
    A = pose_matrix((0.0, 0.0, 0.0))
    assert boxes_overlap(A, h, pose_matrix((0.049, 0.0, 0.0)), h)
    assert not boxes_overlap(A, h, pose_matrix((0.051, 0.0, 0.0)), h)
    assert boxes_overlap(A, h, pose_matrix((0.051, 0.0, 0.0)), h, gap=0.002)
    # turned 45 deg about z, a cube's corner reaches 3.54 cm from its centre
    assert boxes_overlap(A, h, pose_matrix((0.06, 0.0, 0.0), np.pi / 4), h)
    assert not boxes_overlap(A, h, pose_matrix((0.061, 0.0, 0.0), np.pi / 4), h)


def _beside_the_held_block(world, plan: Plan):
    """Halfway through the transfer: (its step index, the step, q there, the centre of a 2 cm cube 0.5 mm beside
    the held block along the pads' width (clear of the fingers), the held block's yaw)."""
    i = _index(plan, "align_with_stack")
    step = plan.steps[i]
    q = step.trajectory.q[len(step.trajectory.q) // 2]
    X_tcp = world.fk(q)
    B = X_tcp @ step.start_state.grasp
    c = B[:3, 3] + X_tcp[:3, 0] * (0.025 + 0.01 + 0.0005)
    return i, step, q, c, float(np.arctan2(B[1, 0], B[0, 0]))


def test_a_held_block_grazing_an_obstacle_fails_though_the_smaller_checker_box_clears_it(solved):
    """The checker's held box is 2 mm smaller per face (world.HELD_MARGIN); execution checks the true
    box against obstacles (a graze Drake's simulator rejects)."""
    from tamp.domains.stack.world import World
    from tamp.types import ObstacleSpec
    world, start, plan = solved
    i, step, q, c, yaw = _beside_the_held_block(world, plan)
    near = ObstacleSpec("post", (0.02, 0.02, 0.02), tuple(c), yaw)
    w2 = World(replace(world.problem, obstacles=world.problem.obstacles + (near,)), render=False)
    assert w2.collision_free(q, step.start_state.with_q(q))  # the smaller checker box passes it
    r = execute(w2, step.start_state, Plan(plan.options, plan.steps[i:]))  # from the transfer on, holding
    assert not r.success and "(held) within 1 mm of post" in r.reason and "align_with_stack" in r.reason, r.reason


def test_under_held_clearance_the_checker_holds_the_full_block_and_its_gap_clear_of_all_but_the_fingers(solved):
    """The refiner plans a transfer inside `World.held_clearance(HELD_OBSTACLE_GAP)`: the checker's held box is then
    the full block plus the gap, so a post 0.5 mm beside the block collides (it passes the smaller box), while the
    fingers that hold the block are still no collision; the box is the smaller one again after."""
    from tamp.domains.stack.execute import HELD_OBSTACLE_GAP
    from tamp.domains.stack.world import World
    from tamp.types import ObstacleSpec
    world, start, plan = solved
    i, step, q, c, yaw = _beside_the_held_block(world, plan)
    s = step.start_state.with_q(q)
    w2 = World(replace(world.problem, obstacles=world.problem.obstacles + (ObstacleSpec("post", (0.02, 0.02, 0.02), tuple(c), yaw),)),
               render=False)
    assert w2.collision_free(q, s)
    with w2.held_clearance(HELD_OBSTACLE_GAP):
        assert not w2.collision_free(q, s)
    assert w2.collision_free(q, s)
    with world.held_clearance(HELD_OBSTACLE_GAP):  # no post: the grown block touches nothing, fingers included
        assert world.collision_free(q, s)


def test_a_transfer_grazing_another_block_fails_though_the_smaller_checker_box_clears_it(solved):
    """The same true-box check holds against other blocks while a block is carried (a blocker beside the
    path: Drake's simulator felt 9 N); only in the transfer, since the lift and the descent start and end
    at the held block's support and target."""
    from tamp.domains.stack.execute import held_hits_obstacle
    from tamp.domains.stack.types import BlockSpec
    from tamp.domains.stack.world import World
    from tamp.geometry import pose_matrix

    world, start, plan = solved
    i, step, q, c, yaw = _beside_the_held_block(world, plan)
    w2 = World(replace(world.problem, blocks=world.problem.blocks + (BlockSpec("pebble", (0.5, 0.5, 0.5, 1.0), 0.02, tuple(c), yaw),)),
               render=False)
    poses = dict(step.start_state.object_poses, pebble=pose_matrix(c, yaw))
    s = replace(step.start_state, object_poses=poses)
    assert w2.collision_free(q, s.with_q(q))  # the smaller checker box passes it
    assert held_hits_obstacle(w2, s.with_q(q)) is None and held_hits_obstacle(w2, s.with_q(q), blocks=True) == "pebble"
    r = execute(w2, s, Plan(plan.options, plan.steps[i:]))
    assert not r.success and "(held) within 1 mm of pebble" in r.reason and "align_with_stack" in r.reason, r.reason


def test_many_boxes_at_once_match_one_by_one():
    from tamp.domains.stack.execute import boxes_overlap, boxes_overlap_many
    from tamp.geometry import pose_matrix
    h = np.full(3, 0.025)
    B = pose_matrix((0.0, 0.0, 0.0), 0.3)
    A = np.stack([pose_matrix((x, 0.01, 0.0), yaw) for x in np.linspace(0.0, 0.09, 10) for yaw in (0.0, 0.4, np.pi / 4)])
    many = boxes_overlap_many(A, h, B, h, 0.001)
    assert many.tolist() == [boxes_overlap(a, h, B, h, 0.001) for a in A]
    assert many.any() and not many.all()


def test_a_transfer_is_timed_only_along_samples_that_keep_the_carried_block_clear(solved):
    """The timed transfer's own samples (what execution checks) must keep the carried block clear: with a post
    beside the path no timing of it does, so timing fails (the refiner then rejects the option)."""
    from tamp.domains.stack.execute import carry_clear
    from tamp.domains.stack.refine import timed
    from tamp.domains.stack.world import World
    from tamp.motion import MotionError
    from tamp.types import ObstacleSpec
    world, start, plan = solved
    i, step, q, c, yaw = _beside_the_held_block(world, plan)
    assert carry_clear(world, step.start_state, step.trajectory.q)
    w2 = World(replace(world.problem, obstacles=world.problem.obstacles + (ObstacleSpec("post", (0.02, 0.02, 0.02), tuple(c), yaw),)),
               render=False)
    assert not carry_clear(w2, step.start_state, step.trajectory.q)
    again = timed(replace(step, trajectory=None), world)
    assert carry_clear(world, step.start_state, again.trajectory.q)
    with pytest.raises(MotionError):
        timed(replace(step, trajectory=None), w2)


def test_the_arm_ends_clear_of_the_blocks_under_it_not_of_every_tower():
    """The end check asks the TCP to stand above what the open gripper could span, so a tower elsewhere may
    stand higher than the tool (a block put down beside a stack it leaves)."""
    from types import SimpleNamespace

    from tamp.domains.stack.execute import CLEARANCE, clear_of_blocks
    from tamp.geometry import pose_matrix

    cube = SimpleNamespace(name="a", dims=(0.05, 0.05, 0.05), height=0.05)
    tower = SimpleNamespace(name="t", dims=(0.05, 0.05, 0.3), height=0.3)
    problem = SimpleNamespace(blocks=[cube, tower])
    poses = {"a": pose_matrix((0.5, 0.0, 0.025)), "t": pose_matrix((0.5, 0.4, 0.15))}
    above_a = pose_matrix((0.5, 0.0, 0.05 + CLEARANCE + 0.01))
    assert clear_of_blocks(above_a, poses, problem)
    assert not clear_of_blocks(pose_matrix((0.5, 0.0, 0.05 + CLEARANCE - 0.01)), poses, problem)
    assert not clear_of_blocks(pose_matrix((0.5, 0.35, 0.2)), poses, problem)  # beside the tower, below its top
