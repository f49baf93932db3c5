"""Contact rules: grasps that reach the block, grasps spoiled by a neighbour, releases and supports."""
import numpy as np

from tamp.domains.stack import contact as physics
from tamp.domains.stack import facts
from tamp.domains.stack.samplers import top_down, yaw_of
from tamp.domains.stack.world import World
from tamp.geometry import pose_matrix
from tests.conftest import make_problem


def arm_at(world, X, q_near):
    sols = world.ik(X, q_near=q_near)
    return min(sols, key=lambda s: np.linalg.norm(s - q_near))


def grasp_state(world, block, dx=0.0, dyaw=0.0, z=None):
    s = world.initial_state()
    B = s.object_poses[block]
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
    B = s.object_poses["red"]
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
    T = s.object_poses["yellow"]
    # the rule's edge: red's centre of mass over yellow's top, COM_MARGIN inside its edge (1.5 cm of the
    # centre along yellow's axes); physics (sim.py) keeps 2.0 cm and topples 2.25 cm, so the 1.5-3.5 cm
    # band the old 3.5 cm tolerance accepted (2.5-3.5 cm: the centre of mass off the support) is rejected
    edge = 0.05 / 2 - physics.COM_MARGIN
    c, si = np.cos(yaw_of(T)), np.sin(yaw_of(T))
    along, across = np.array([c, si, 0.0]), np.array([-si, c, 0.0])
    for offset in (0.0, 0.01, edge - 0.0005, edge + 0.0005, 0.02, 0.025, 0.03, 0.034, 0.045):
        # along either axis, and diagonally (where each axis carries offset / sqrt 2)
        for direction, per_axis in ((along, 1.0), (-across, 1.0), ((along + across) / np.sqrt(2), 1 / np.sqrt(2))):
            d = offset * direction
            expect_d = offset * per_axis <= edge
            X = pose_matrix(T[:3, 3] + d + [0.0, 0.0, 0.06], yaw_of(T)) @ np.linalg.inv(s.grasp)
            q = arm_at(w, X, s.q)
            out = physics.release(w, s.with_q(q))
            assert out.ok == expect_d, (offset, direction, out.reason)
            if expect_d:
                assert ("red", "yellow") in facts.symbolic_state(w, out.state).on
            else:
                assert "centre of mass" in out.reason and "topples" in out.reason, out.reason
    high = arm_at(w, pose_matrix(T[:3, 3] + [0.0, 0.0, 0.15], yaw_of(T)) @ np.linalg.inv(s.grasp), s.q)
    assert not physics.release(w, s.with_q(high)).ok  # dropped from 10 cm


def test_symbolic_state_reads_stacks_from_geometry(stack_world):
    s = stack_world.initial_state()
    assert facts.symbolic_state(stack_world, s).on == frozenset()


def test_a_release_that_tips_the_stack_under_it_is_refused(stack_world):
    """Each block down a stack must carry the blocks above it with their joint centre of mass over its top: red
    released 1.4 cm further along from green, itself 1.4 cm off yellow, stands on green alone but tips the pair
    off yellow (their centre 2.1 cm out); released back over yellow's centre, the pair stands."""
    from dataclasses import replace

    w = stack_world
    s = physics.grasp(w, grasp_state(w, "red"), "red").state
    Y = s.object_poses["yellow"]
    along = np.array([np.cos(yaw_of(Y)), np.sin(yaw_of(Y)), 0.0])
    G = pose_matrix(Y[:3, 3] + 0.014 * along + [0.0, 0.0, 0.05], yaw_of(Y))
    s = replace(s, object_poses={**s.object_poses, "green": G}, _cache={})
    for step, ok in ((0.014, False), (-0.014, True)):
        X = pose_matrix(G[:3, 3] + step * along + [0.0, 0.0, 0.06], yaw_of(Y)) @ np.linalg.inv(s.grasp)
        out = physics.release(w, s.with_q(arm_at(w, X, s.q)))
        assert out.ok == ok, out.reason
        if ok:
            assert ("red", "green") in facts.symbolic_state(w, out.state).on
        else:
            assert out.kind == "tower_offset" and "2 blocks above yellow" in out.reason, out.reason
