"""Contact rules: grasps that reach the block, grasps spoiled by a neighbour, releases and supports."""
import numpy as np

from tamp.domains.stack import contact as physics
from tamp.domains.stack.samplers import top_down, yaw_of
from tamp.domains.stack.world import World
from tamp.geometry import pose_matrix
from tests.conftest import make_problem


def arm_at(world, X, q_near):
    sols = world.ik(X, q_near=q_near)
    return min(sols, key=lambda s: np.linalg.norm(s - q_near))


def grasp_state(world, block, dx=0.0, dyaw=0.0, z=None):
    s = world.initial_state()
    B = s.block_poses[block]
    pos = B[:3, 3] + [dx, 0.0, 0.0]
    if z is not None:
        pos[2] = z
    q = arm_at(world, top_down(pos, yaw_of(B) + dyaw), s.q)
    return s.with_q(q, gripper=0.085)


def test_centred_grasp_holds_the_block_and_off_centre_grasp_misses(stack_world):
    out = physics.grasp(stack_world, grasp_state(stack_world, "red"), "red")
    assert out.ok, out.reason
    assert out.state.held == "red" and abs(out.state.grasp[1, 3]) < 1e-9
    miss = physics.grasp(stack_world, grasp_state(stack_world, "red", z=0.07), "red")
    assert not miss.ok and "missed" in miss.reason
    skew = physics.grasp(stack_world, grasp_state(stack_world, "red", dyaw=np.deg2rad(30)), "red")
    assert not skew.ok


def test_neighbouring_block_in_the_fingers_sweep_spoils_the_grasp():
    # blue sits 6.5 cm from red along red's closing axis: the open finger comes down on it
    world = World(make_problem(spots=((-0.50, 0.10), (-0.50, 0.165), (-0.38, -0.2), (-0.62, -0.2)),
                               obstacle_xy=None), render=False)
    s = world.initial_state()
    B = s.block_poses["red"]
    yaw = yaw_of(B)  # fingers closing along world y, towards blue
    q = arm_at(world, top_down(B[:3, 3], yaw), s.q)
    out = physics.grasp(world, s.with_q(q, gripper=0.085), "red")
    assert not out.ok and ("blue" in out.reason or "collide" in out.reason or "stopped" in out.reason), out.reason
    # turned a quarter, the fingers close along x, away from blue: the grasp works
    q2 = arm_at(world, top_down(B[:3, 3], yaw_of(B) + np.pi / 2), s.q)
    ok = physics.grasp(world, s.with_q(q2, gripper=0.085), "red")
    assert ok.ok, ok.reason


def test_release_on_target_top_makes_a_stack_and_off_edge_falls(stack_world):
    w = stack_world
    s = physics.grasp(w, grasp_state(w, "red"), "red").state
    T = s.block_poses["yellow"]
    tol = physics.STACK_TOLERANCE  # the rule's edge: both sides of it, including the 2.5-3.5 cm band
    for offset, expect in ((0.0, True), (0.02, True), (0.025, True), (0.03, True), (tol - 0.001, True),
                           (tol + 0.001, False), (0.045, False)):
        X = pose_matrix(T[:3, 3] + [offset, 0.0, 0.06], yaw_of(T)) @ np.linalg.inv(s.grasp)
        q = arm_at(w, X, s.q)
        out = physics.release(w, s.with_q(q))
        assert out.ok == expect, (offset, out.reason)
        if expect:
            assert ("red", "yellow") in physics.symbolic_state(w, out.state).on
    high = arm_at(w, pose_matrix(T[:3, 3] + [0.0, 0.0, 0.15], yaw_of(T)) @ np.linalg.inv(s.grasp), s.q)
    assert not physics.release(w, s.with_q(high)).ok  # dropped from 10 cm


def test_symbolic_state_reads_stacks_from_geometry(stack_world):
    s = stack_world.initial_state()
    assert physics.symbolic_state(stack_world, s).on == frozenset()
