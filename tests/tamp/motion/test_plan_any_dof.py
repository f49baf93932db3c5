"""`plan_joint_path` plans in the start's joint count: a 7-joint query around boxes in joint space, with plain
callables (no Drake), and a goal or limits of another length refused in words."""
import numpy as np
import pytest

from tamp.motion import plan_joint_path

from .boxes import box_callables

LO, HI = -np.pi * np.ones(7), np.pi * np.ones(7)
START = np.array([-1.5, 0.0, 0.2, 0.0, -0.3, 0.0, 0.1])
GOAL = np.array([1.5, 0.1, 0.0, 0.4, 0.0, 0.2, 0.0])
# a wall across q0 = 0 that the straight line meets (the way round is q1 > 0.6 or q1 < -0.6), and a block beside
BOXES = [(np.array([-0.3, -0.6, -3.2, -3.2, -3.2, -3.2, -3.2]), np.array([0.3, 0.6, 3.2, 3.2, 3.2, 3.2, 3.2])),
         (np.array([0.6, 0.6, -0.5, -0.5, -0.5, -0.5, -0.5]), np.array([1.0, 1.2, 0.5, 0.5, 0.5, 0.5, 0.5]))]


def test_a_seven_joint_query_is_planned_around_boxes_and_repeats_for_its_seed():
    free, edge = box_callables(BOXES)
    assert not edge(START, GOAL)  # the straight joint line is blocked: a search is needed
    path = plan_joint_path(START, [GOAL], state_free=free, edge_free=edge, lower=LO, upper=HI, certify_edge=edge,
                           seed=3)
    w = path.waypoints
    assert path.planner == "RRTConnect" and path.certified and w.shape[1] == 7 and len(w) >= 3
    assert np.array_equal(w[0], START) and np.array_equal(w[-1], GOAL)
    assert all(free(q) for q in w) and all(edge(a, b) for a, b in zip(w[:-1], w[1:]))
    assert path.extras["shortcut_checks"] > 0 and path.length_after <= path.extras["length_before_shortcut"]
    again = plan_joint_path(START, [GOAL], state_free=free, edge_free=edge, lower=LO, upper=HI, certify_edge=edge,
                            seed=3)
    assert np.array_equal(again.waypoints, w)


def test_a_seven_joint_query_with_ompls_own_state_checks():
    """edge_free=None: OMPL's discrete validator checks the seven-joint states along every edge."""
    free, _ = box_callables(BOXES)
    path = plan_joint_path(START, GOAL, state_free=free, edge_free=None, lower=LO, upper=HI, resolution=0.05, seed=1)
    assert path.waypoints.shape[1] == 7 and np.array_equal(path.waypoints[-1], GOAL) and path.state_checks > 0
    assert all(free(q) for q in path.waypoints)


def test_a_goal_or_limits_of_another_length_than_the_start_are_refused():
    free, edge = box_callables(BOXES)
    with pytest.raises(ValueError, match="goal 1 has 6 joint values, the start 7"):
        plan_joint_path(START, [GOAL, GOAL[:6]], state_free=free, edge_free=edge, lower=LO, upper=HI)
    with pytest.raises(ValueError, match="goal 0 has 8 joint values, the start 7"):
        plan_joint_path(START, np.zeros(8), state_free=free, edge_free=edge, lower=LO, upper=HI)
    with pytest.raises(ValueError, match="lower has 6, upper 7"):
        plan_joint_path(START, [GOAL], state_free=free, edge_free=edge, lower=LO[:6], upper=HI)
