"""World.colliding_pairs: what a collision check found, named as a user reads it."""
import numpy as np

from tamp import load_problem, make_world


def test_the_colliding_pairs_of_a_configuration_name_the_robot_body_and_what_it_touches():
    problem = load_problem("explicit_scene")
    world = make_world(problem)
    state = world.initial_state()
    assert world.colliding_pairs(state.q, state) == [] and world.collision_free(state.q, state)
    X = world.fk(state.q)
    X[2, 3] = -0.05  # the tool 5 cm into the table
    q = world.ik(X)[0]
    pairs = world.colliding_pairs(q, state)
    assert not world.collision_free(q, state)
    assert ("left_finger", "table_top") in pairs and all(len(p) == 2 for p in pairs)


def test_a_held_block_in_collision_is_named_as_held():
    """The held block rides on the tool: inside the table it is reported as 'held red' against the table."""
    problem = load_problem("explicit_scene")
    world = make_world(problem)
    state = world.initial_state()
    grasp = np.eye(4)  # the block's centre at the tool point
    held = state.__class__(q=state.q, gripper=0.05, object_poses=state.object_poses, held="red", grasp=grasp)
    X = world.fk(state.q)
    X[2, 3] = 0.0  # the tool at the table top: half the block below it
    q = world.ik(X)[0]
    assert any(a == "held red" and b == "table_top" for a, b in world.colliding_pairs(q, held))
