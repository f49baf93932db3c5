"""Our UR5 model's kinematics against an independent DH implementation and ur-analytic-ik."""
import numpy as np
import pytest

from tamp.arm import ur5 as kinematics


@pytest.fixture(scope="module")
def world(stack_world):
    return stack_world


def random_q(rng, n):
    return rng.uniform(kinematics.JOINT_LOWER, kinematics.JOINT_UPPER, size=(n, 6))


def test_drake_model_matches_dh_parameters(world):
    rng = np.random.default_rng(0)
    for q in random_q(rng, 50):
        X_model = world.fk_model(q, "tool0")
        X_dh = kinematics.X_BASELINK_DH @ kinematics.dh_forward(q)
        assert np.abs(X_model - X_dh).max() < 1e-6


def test_tcp_fk_matches_drake_model_and_ur_analytic_ik(world):
    rng = np.random.default_rng(1)
    for q in random_q(rng, 50):
        X_model = world.fk_model(q, "tool_tcp")
        assert np.abs(world.fk(q) - X_model).max() < 1e-6
        X_dh_tcp = kinematics.X_BASELINK_DH @ kinematics.dh_forward(q) @ kinematics.X_TOOL0_TCP
        assert np.abs(world.fk(q) - X_dh_tcp).max() < 1e-6


def test_ik_round_trip_returns_all_solutions_within_limits(world):
    rng = np.random.default_rng(2)
    for q in rng.uniform(-np.pi, np.pi, size=(50, 6)):
        X = world.fk(q)
        sols = world.ik(X)
        assert 1 <= len(sols) <= 8
        for s in sols:
            assert kinematics.within_limits(s)
            assert np.abs(world.fk(s) - X).max() < 1e-6
        # The configuration we started from is one of them (up to whole turns of a joint).
        wrapped = [(s - q + np.pi) % (2 * np.pi) - np.pi for s in sols]
        assert min(np.abs(d).max() for d in wrapped) < 1e-6


def test_ik_q_near_picks_the_alias_nearest_the_reference():
    q = np.array([0.3, -1.3, -1.8, -0.3, 1.5, 1.6])
    near = q + np.array([-2 * np.pi, 0, 0, 2 * np.pi, 0, -2 * np.pi])
    sols = kinematics.tcp_inverse(kinematics.tcp_forward(q), q_near=near)
    assert min(np.abs(s - near).max() for s in sols) < 1e-6


def test_all_aliases_are_within_limits_and_reach_the_pose():
    q = np.array([0.3, -1.3, -1.8, -0.3, 1.5, 1.6])
    X = kinematics.tcp_forward(q)
    sols = kinematics.tcp_inverse(X, all_aliases=True)
    assert len(sols) > 8
    for s in sols:
        assert kinematics.within_limits(s)
        assert np.abs(kinematics.tcp_forward(s) - X).max() < 1e-6


def test_unreachable_pose_has_no_solution():
    X = np.eye(4)
    X[:3, 3] = [2.0, 0.0, 0.5]
    assert kinematics.tcp_inverse(X) == []
    assert kinematics.closest_ik(X, np.zeros(6)) is None
