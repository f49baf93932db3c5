"""World: collisions (self, table, obstacle, held block), camera, observations."""
import numpy as np
import pytest
from pydrake.planning import RobotCollisionType

from tamp.state import WorldState

DOWN = np.diag([1.0, -1.0, -1.0])  # TCP z axis pointing at the table


def tcp_down(x, y, z, yaw=0.0):
    c, s = np.cos(yaw), np.sin(yaw)
    X = np.eye(4)
    X[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ DOWN
    X[:3, 3] = [x, y, z]
    return X


def arm_at(world, X, q_near=None):
    q_near = np.array([0.3, -1.33, -1.8, -0.27, 1.5, 1.6]) if q_near is None else q_near
    sols = world.ik(X, q_near=q_near)
    assert sols, "test pose must be reachable"
    return min(sols, key=lambda s: np.linalg.norm(s - q_near))


def holding(state, name, gripper=0.05):
    return state.grasped(name, np.eye(4), gripper)


def test_start_configuration_is_free(stack_world):
    s = stack_world.initial_state()
    assert stack_world.collision_free(s.q, s)


def test_held_block_inside_table_is_a_collision_but_bare_arm_is_free(stack_world):
    w = stack_world
    s = w.initial_state()
    q = arm_at(w, tcp_down(-0.30, 0.25, 0.015))  # fingertips 5 mm above the table
    assert w.collision_free(q, s)
    assert not w.collision_free(q, holding(s, "red"))
    # lifted clear, the same grasp is free again
    q_up = arm_at(w, tcp_down(-0.30, 0.25, 0.10))
    assert w.collision_free(q_up, holding(s, "red"))


def test_held_block_pushed_into_obstacle_is_a_collision(stack_world):
    w = stack_world
    s = w.initial_state()
    ob = w.problem.obstacles[0]
    top = ob.position[2] + ob.size[2] / 2
    q = arm_at(w, tcp_down(ob.position[0], ob.position[1], top + 0.02, ob.yaw))  # block 3 mm into its top
    assert w.collision_free(q, s)
    assert not w.collision_free(q, holding(s, "blue"))
    q_clear = arm_at(w, tcp_down(ob.position[0], ob.position[1], top + 0.05, ob.yaw))
    assert w.collision_free(q_clear, holding(s, "blue"))


def test_open_fingers_straddle_a_block_but_closed_fingers_collide_with_it(stack_world):
    w = stack_world
    s = w.initial_state()
    X_block = s.object_poses["green"]
    yaw = np.arctan2(X_block[1, 0], X_block[0, 0])
    q = arm_at(w, tcp_down(X_block[0, 3], X_block[1, 3], 0.04, yaw))  # fingertips 2 cm down the block's sides
    assert w.collision_free(q, s.with_q(q, gripper=0.085))
    assert not w.collision_free(q, s.with_q(q, gripper=0.02))


def test_arm_folded_onto_itself_is_a_self_collision(stack_world):
    w = stack_world
    s = w.initial_state()
    upright = np.array([0.0, -1.57, 0.0, 0.0, 0.0, 0.0])
    folded = np.array([0.0, -1.57, 2.9, 0.0, 0.0, 0.0])
    assert w.collision_free(upright, s)
    assert not w.collision_free(folded, s)
    clearance = w.checker.CalcRobotClearance(w.positions(folded, s), 0.0)
    kinds = {t for t, d in zip(clearance.collision_types(), clearance.distances()) if d < 0}
    assert RobotCollisionType.kSelfCollision in kinds


def test_edge_check_catches_a_sweep_through_the_obstacle():
    from tamp.domains.stack.world import World
    from tests.conftest import make_problem

    w = World(make_problem(spots=((-0.62, -0.25), (-0.62, 0.25), (-0.30, -0.25), (-0.30, 0.25))), render=False)
    s = w.initial_state()
    ob = w.problem.obstacles[0]
    a = arm_at(w, tcp_down(ob.position[0], ob.position[1] - 0.15, 0.05))
    b = arm_at(w, tcp_down(ob.position[0], ob.position[1] + 0.15, 0.05), q_near=a)
    c = arm_at(w, tcp_down(ob.position[0], ob.position[1] + 0.15, 0.25), q_near=a)
    assert w.collision_free(a, s) and w.collision_free(b, s)
    assert not w.edge_collision_free(a, b, s)
    assert w.collision_free(c, s)


def test_render_is_a_64x64_rgb_image_that_shows_the_blocks(stack_world):
    w = stack_world
    s = w.initial_state()
    img = w.render(s)
    assert img.shape == (64, 64, 3) and img.dtype == np.uint8
    r, g, b = (img[..., i].astype(int) for i in range(3))
    assert ((r > 150) & (g < 80) & (b < 80)).sum() >= 4  # the red block
    assert ((b > 150) & (r < 90) & (g < 120)).sum() >= 4  # the blue block
    moved = w.render(s.with_q(np.array([0.0, -1.57, 0.0, 0.0, 0.0, 0.0])))
    assert np.abs(moved.astype(int) - img.astype(int)).sum() > 1000


def test_held_block_is_rendered_at_the_gripper(stack_world):
    w = stack_world
    s = w.initial_state()
    q = arm_at(w, tcp_down(-0.40, 0.0, 0.30))
    free = w.render(s.with_q(q))
    held = w.render(holding(s.with_q(q), "red"))
    assert np.abs(free.astype(int) - held.astype(int)).sum() > 500


def test_observe_matches_fk(stack_world):
    w = stack_world
    s = w.initial_state()
    obs = w.observe(s)
    X = w.fk(s.q)
    assert obs.image.shape == (64, 64, 3)
    assert np.allclose(obs.ee_pose[:3], X[:3, 3])
    assert obs.q.shape == (6,) and obs.gripper == pytest.approx(s.gripper)


def test_world_state_is_a_read_only_value():
    s = WorldState(q=np.zeros(6), gripper=0.085, object_poses={"red": np.eye(4)})
    with pytest.raises(ValueError):
        s.q[0] = 1.0
    with pytest.raises(ValueError):
        WorldState(q=np.zeros(6), gripper=0.0, object_poses={}, held="red", grasp=np.eye(4))
    moved = s.with_q(np.ones(6))
    assert s.q[0] == 0.0 and moved.q[0] == 1.0
