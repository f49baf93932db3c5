"""Motion: OMPL planning over Drake checks, typed failures, certification, Cartesian moves, timing."""
import numpy as np
import pytest

from tamp.arm import ur5 as kinematics
from tamp.motion import CartesianPathError, GoalInCollision, NoIKSolution, PlanningTimeout, StartInCollision, plan_joint_path, seed_planning
from tamp.arm import MotionPlanner, cartesian_path, certify_path, edge_free_bisect, time_parameterize
from tests.tamp.domains.stack.test_world import arm_at, tcp_down

FINE = 0.002  # rad: the independent re-check's step


def dense_free(world, waypoints, state, step=FINE):
    """Independent check: world.collision_free at every `step` rad along each edge."""
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        for k in range(n + 1):
            if not world.collision_free(a + (b - a) * k / n, state):
                return False
    return True


def assert_good_path(world, path, start, state, goal=None):
    w = path.waypoints
    assert path.certified
    assert np.array_equal(w[0], start)
    if goal is not None:
        assert np.allclose(w[-1], goal, atol=1e-12)
    assert dense_free(world, w, state)
    assert path.length_after <= path.length_before_simplify + 1e-9
    assert path.edge_checks >= 1 and path.state_checks >= 1


@pytest.fixture(scope="module")
def open_world():
    """Blocks far from the obstacle, so the arm may pass low on either side of it."""
    from tamp.domains.stack.world import World
    from tests.conftest import make_problem

    return World(make_problem(spots=((-0.62, -0.25), (-0.62, 0.25), (-0.30, -0.25), (-0.30, 0.25))), render=False)


@pytest.fixture(scope="module")
def around(open_world):
    """Start and goal low over the table on either side of the obstacle."""
    w = open_world
    ob = w.problem.obstacles[0]
    a = arm_at(w, tcp_down(ob.position[0], ob.position[1] - 0.15, 0.05))
    b = arm_at(w, tcp_down(ob.position[0], ob.position[1] + 0.15, 0.05), q_near=a)
    return a, b


def test_path_goes_around_the_obstacle_where_the_straight_line_collides(open_world, around):
    w, (a, b) = open_world, around
    s = w.initial_state()
    assert not w.edge_collision_free(a, b, s)
    path = MotionPlanner(w, seed=0).plan(a, b, s)
    assert path.planner == "RRTConnect" and len(path) >= 3
    assert_good_path(w, path, a, s, goal=b)


def test_free_straight_line_is_returned_directly(open_world, around):
    w, (a, _) = open_world, around
    s = w.initial_state()
    X = w.fk(a)
    X[2, 3] += 0.15
    path = MotionPlanner(w, seed=0).plan(a, X, s)
    assert path.planner == "direct" and len(path) == 2 and path.edge_checks == 1
    assert np.allclose(w.fk(path.goal), X, atol=1e-9)
    assert_good_path(w, path, a, s)


def test_a_held_block_that_would_sweep_through_the_obstacle_forces_a_detour(open_world):
    w = open_world
    s = w.initial_state()
    ob = w.problem.obstacles[0]
    grasp = np.eye(4)
    grasp[2, 3] = 0.06  # the block hangs 6 cm below the TCP (TCP z points down)
    held = s.grasped("red", grasp, 0.05)
    a = arm_at(w, tcp_down(ob.position[0], ob.position[1] - 0.18, 0.16))
    b = arm_at(w, tcp_down(ob.position[0], ob.position[1] + 0.18, 0.16), q_near=a)
    assert w.edge_collision_free(a, b, s)  # the bare arm passes above the obstacle
    assert not w.edge_collision_free(a, b, held)  # the hanging block would not
    planner = MotionPlanner(w, seed=1)
    assert planner.plan(a, b, s).planner == "direct"
    path = planner.plan(a, b, held)
    assert path.planner != "direct" and len(path) >= 3
    assert_good_path(w, path, a, held, goal=b)


def test_start_in_collision_is_a_typed_error(stack_world):
    s = stack_world.initial_state()
    folded = np.array([0.0, -1.57, 2.9, 0.0, 0.0, 0.0])
    with pytest.raises(StartInCollision, match="start in collision"):
        MotionPlanner(stack_world).plan(folded, s.q, s)


def test_goal_in_collision_is_a_typed_error(stack_world):
    w = stack_world
    s = w.initial_state()
    ob = w.problem.obstacles[0]
    X = tcp_down(ob.position[0], ob.position[1], ob.position[2], ob.yaw + np.pi / 4)  # fingers in the obstacle
    n = len(w.ik(X, q_near=s.q))
    assert n >= 1
    with pytest.raises(GoalInCollision, match=f"all {n} IK solution"):
        MotionPlanner(w).plan(s.q, X, s)
    with pytest.raises(GoalInCollision, match="goal in collision"):
        MotionPlanner(w).plan(s.q, np.array([0.0, -1.57, 2.9, 0.0, 0.0, 0.0]), s)


def test_unreachable_pose_is_a_typed_error(stack_world):
    s = stack_world.initial_state()
    with pytest.raises(NoIKSolution, match="no IK solution"):
        MotionPlanner(stack_world).plan(s.q, tcp_down(-2.0, 0.0, 0.2), s)


def test_same_seed_gives_the_same_path(open_world, around):
    w, (a, b) = open_world, around
    s = w.initial_state()
    planner = MotionPlanner(w)  # no seed of its own: the module's seeding function sets it
    seed_planning(7)
    p1 = planner.plan(a, b, s)
    seed_planning(7)
    p2 = planner.plan(a, b, s)
    assert p1.planner == "RRTConnect"
    assert np.array_equal(p1.waypoints, p2.waypoints)
    assert p1.edge_checks == p2.edge_checks


def test_core_planner_takes_plain_callables():
    """plan_joint_path knows nothing of Drake: a wall in joint space with a gap at q1 > 0.5."""
    def free(q):
        return not (abs(q[0]) < 0.2 and q[1] < 0.5)

    def edge(a, b):
        return all(free(a + (b - a) * t) for t in np.linspace(0.0, 1.0, 50))

    lo, hi = -np.ones(6), np.ones(6)
    start, goal = np.array([-0.6, 0, 0, 0, 0, 0.0]), np.array([0.6, 0, 0, 0, 0, 0.0])
    path = plan_joint_path(start, [goal], state_free=free, edge_free=edge, lower=lo, upper=hi, seed=3)
    assert not path.certified and path.planner == "RRTConnect"
    assert np.array_equal(path.waypoints[0], start) and np.array_equal(path.waypoints[-1], goal)
    assert all(edge(p, q) for p, q in zip(path.waypoints[:-1], path.waypoints[1:]))
    with pytest.raises(StartInCollision):
        plan_joint_path(np.zeros(6), [goal], state_free=free, edge_free=edge, lower=lo, upper=hi)
    with pytest.raises(PlanningTimeout):  # a wall across the whole space at 0.1 < q0 < 0.3
        plan_joint_path(start, [goal], state_free=lambda q: q[0] < 0.1 or q[0] > 0.3,
                        edge_free=lambda p, q: (p[0] < 0.1) == (q[0] < 0.1), lower=lo, upper=hi, max_checks=300)


@pytest.mark.parametrize("name", ["PRM", "RRTstar", "BITstar", "KPIECE1"])
def test_other_ompl_planners_by_name(open_world, around, name):
    w, (a, b) = open_world, around
    s = w.initial_state()
    path = MotionPlanner(w, planner=name, seed=0).plan(a, b, s, max_checks=15000)
    assert path.planner == name
    assert_good_path(w, path, a, s, goal=b)


def test_unknown_planner_is_refused(open_world):
    with pytest.raises(ValueError, match="unknown OMPL planner"):
        MotionPlanner(open_world, planner="NoSuchPlanner")


def test_certify_path_rejects_a_sweep_through_the_obstacle(open_world, around):
    w, (a, b) = open_world, around
    s = w.initial_state()
    assert not certify_path(w, np.array([a, b]), s)
    up = arm_at(w, tcp_down(-0.46, -0.15, 0.25), q_near=a)
    assert certify_path(w, np.array([a, up]), s)
    low = arm_at(w, tcp_down(-0.30, 0.0, 0.015), q_near=a)  # fingertips 5 mm above the table
    assert certify_path(w, np.array([low]), s)
    assert not certify_path(w, np.array([low]), s.grasped("red", np.eye(4), 0.05))  # the block in the table


def test_certify_path_agrees_with_certifying_each_edge_alone(open_world, around, rng):
    """The path walk steps across vertices as far as a clearance bounds: the verdict is the edge-by-edge one."""
    from tamp.arm import certify_edge

    w, (a, b) = open_world, around
    s = w.initial_state()
    held = s.grasped("red", np.eye(4), 0.05)
    verdicts = set()
    for _ in range(12):
        path = np.cumsum(np.vstack([a, rng.normal(0.0, 0.08, (rng.integers(2, 9), 6))]), axis=0)
        for st in (s, held):
            alone = all(certify_edge(w, p, q, st) for p, q in zip(path[:-1], path[1:]))
            assert certify_path(w, path, st) == alone
            verdicts.add(alone)
    assert verdicts == {True, False}  # the draws met both verdicts
    assert not certify_path(w, np.array([a, a, b]), s)


def test_a_densely_sampled_path_is_certified_with_fewer_queries_than_it_has_edges(open_world, around):
    """A timed trajectory's samples are close together: one clearance query covers many of its edges, and the
    same dense sampling through the obstacle is still rejected."""
    w, (a, b) = open_world, around
    s = w.initial_state()
    up = arm_at(w, tcp_down(-0.46, -0.15, 0.25), q_near=a)
    free = a + np.linspace(0.0, 1.0, 201)[:, None] * (up - a)
    stats: dict = {}
    assert certify_path(w, free, s, stats=stats)
    assert stats["samples"] < 100  # 200 edges
    assert not certify_path(w, a + np.linspace(0.0, 1.0, 201)[:, None] * (b - a), s)


def test_a_paths_next_segment_check_agrees_with_drakes_edge_check(open_world, around, rng):
    """World.step_collision_free skips the vertex the previous segment checked, and nothing else."""
    w, (a, b) = open_world, around
    s = w.initial_state()
    held = s.grasped("red", np.eye(4), 0.05)
    verdicts = set()
    for _ in range(40):
        q1 = a + rng.normal(0.0, 0.1, 6)
        q2 = q1 + rng.normal(0.0, rng.choice([0.005, 0.05, 0.3]), 6)
        for st in (s, held):
            if w.collision_free(q1, st):
                assert w.step_collision_free(q1, q2, st) == w.edge_collision_free(q1, q2, st)
                verdicts.add(w.edge_collision_free(q1, q2, st))
    assert verdicts == {True, False}
    assert not w.step_collision_free(a, b, s)


def test_bisection_edge_check_agrees_with_drakes_edge_check(open_world, around, rng):
    from tamp.arm.edges import bisection_levels

    for n in (1, 2, 7, 64, 100):
        assert sorted(np.concatenate(bisection_levels(n) or (np.zeros(0, int),)).tolist()) == list(range(1, n))
    w, (a, b) = open_world, around
    s = w.initial_state()
    held = s.grasped("red", np.eye(4), 0.05)
    for _ in range(30):
        q = a + rng.normal(0.0, 0.6, 6)
        for st in (s, held):
            assert edge_free_bisect(w, a, q, st) == w.edge_collision_free(a, q, st)
    assert not edge_free_bisect(w, a, b, s)


def test_cartesian_descend_and_lift(stack_world):
    w = stack_world
    s = w.initial_state()
    X_block = s.object_poses["green"]
    yaw = np.arctan2(X_block[1, 0], X_block[0, 0])
    x, y = X_block[0, 3], X_block[1, 3]
    above = arm_at(w, tcp_down(x, y, 0.15, yaw))
    X_grasp = tcp_down(x, y, 0.04, yaw)  # fingertips 1 cm above the table, straddling the block
    down = cartesian_path(w, above, X_grasp, s)
    assert down.certified and down.planner == "cartesian"
    assert np.allclose(w.fk(down.goal), X_grasp, atol=1e-9)
    tcp = np.array([w.fk(q)[:3, 3] for q in down.waypoints])
    assert np.allclose(tcp[:, :2], [x, y], atol=1e-6)  # the tool moves on the vertical line
    assert np.all(np.diff(tcp[:, 2]) < 0)
    assert np.max(np.abs(np.diff(down.waypoints, axis=0))) < 0.2
    assert dense_free(w, down.waypoints, s)
    held = s.grasped("green", np.linalg.inv(X_grasp) @ X_block, 0.05)
    up = cartesian_path(w, down.goal, tcp_down(x, y, 0.20, yaw), held)
    assert up.certified and dense_free(w, up.waypoints, held)


def test_cartesian_move_into_the_obstacle_raises(open_world, around):
    w, (a, _) = open_world, around
    s = w.initial_state()
    ob = w.problem.obstacles[0]
    with pytest.raises(CartesianPathError, match="collision"):
        cartesian_path(w, a, tcp_down(ob.position[0], ob.position[1] + 0.15, 0.05), s)


def test_time_parameterization_respects_limits_and_rests_at_the_ends(open_world, around):
    w, (a, b) = open_world, around
    s = w.initial_state()
    planner = MotionPlanner(w, seed=0)
    path = planner.plan(a, b, s)
    vmax, amax = kinematics.MAX_JOINT_SPEED, 3.0
    traj = planner.trajectory(path, s, dt=0.02, vmax=vmax, amax=amax)
    assert np.array_equal(traj.q[0], path.start) and np.array_equal(traj.q[-1], path.goal)
    assert np.all(traj.qd[0] == 0.0) and np.all(traj.qd[-1] == 0.0)
    assert np.all(np.abs(traj.qd) <= vmax * 1.01)
    assert np.all(np.diff(traj.t) > 0) and np.all(np.diff(traj.t) <= 0.02 + 1e-9)
    acc = np.diff(traj.qd, axis=0) / np.diff(traj.t)[:, None]
    assert np.all(np.abs(acc) <= amax * 1.05)
    assert np.max(np.abs(traj.qd)) > 0.5 * vmax or traj.duration > 0  # it actually moves
    assert dense_free(w, traj.q, s)  # the sampled trajectory itself is collision-free
    # A sharp corner is taken slowly: speed at the corner is well below the top speed.
    corner = np.array([[0, 0, 0, 0, 0, 0], [1.5, 0, 0, 0, 0, 0], [1.5, 1.5, 0, 0, 0, 0]], float)
    tr = time_parameterize(corner, kinematics.MAX_JOINT_SPEED, kinematics.MAX_ACCELERATION)
    k = int(np.argmin(np.linalg.norm(tr.q - corner[1], axis=1)))
    assert np.linalg.norm(tr.qd[k]) < 0.5 * vmax
    assert tr.deviation < 0.02
    assert np.all(np.abs(tr.qd) <= vmax * 1.01)


def test_shortcut_shortens_within_its_checks_and_stays_certified(open_world, around):
    """The counted shortcut after the search: no longer than the old simplification, every edge
    certified and densely free, its checks within the allowance, the checker's padding restored."""
    w, (a, b) = open_world, around
    s = w.initial_state()
    old = MotionPlanner(w, seed=3, shortcut_checks=0).plan(a, b, s)
    new = MotionPlanner(w, seed=3, shortcut_checks=40).plan(a, b, s)
    assert old.extras["shortcut_checks"] == 0
    assert 0 < new.extras["shortcut_checks"] <= 40
    assert new.length_after <= old.length_after + 1e-9
    assert_good_path(w, new, a, s, goal=b)
    assert certify_path(w, new.waypoints, s)
    assert float(np.max(w.checker.GetPaddingMatrix())) == 0.0
    again = MotionPlanner(w, seed=3, shortcut_checks=40).plan(a, b, s)
    assert np.array_equal(again.waypoints, new.waypoints)
