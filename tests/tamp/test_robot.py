"""tamp.robot: a robot description checks its sizes when it is made, and its limits test a configuration's shape
as well as its values."""
from pathlib import Path

import numpy as np
import pytest

from tamp.robot import RobotDescription


def _two_joints(**over):
    fields = dict(name="two", joint_names=("a", "b"), lower=(-1.0, -2.0), upper=(1.0, 2.0), max_velocity=1.0,
                  max_acceleration=2.0, max_effort=(5.0, 5.0), model_file=Path("x.urdf"), base_link="base",
                  tcp_frame="tcp", forward=lambda q, X: X, inverse=lambda X, B, q_near=None: [])
    fields.update(over)
    return RobotDescription(**fields)


def test_one_value_stands_for_every_joint_and_arrays_are_read_only():
    robot = _two_joints()
    assert robot.dof == 2 and np.array_equal(robot.max_velocity, [1.0, 1.0])
    with pytest.raises(ValueError):
        robot.lower[0] = 0.0


def test_a_limit_of_the_wrong_length_or_order_is_refused():
    with pytest.raises(ValueError, match="upper has 3 values for 2 joints"):
        _two_joints(upper=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="lower joint limit is above its upper one"):
        _two_joints(lower=(2.0, -2.0))


def test_within_limits_checks_the_length_and_every_joint():
    robot = _two_joints()
    assert robot.within_limits([0.5, -1.5])
    assert not robot.within_limits([0.5, -2.5])
    assert not robot.within_limits([0.5, 0.5, 0.5])


def test_where_objects_may_stand_defaults_to_no_check_and_a_bad_range_is_refused():
    robot = _two_joints()
    assert robot.reach == (0.0, float("inf")) and robot.base_radius == 0.0 and robot.base_z == (0.0, 0.0)
    assert _two_joints(reach=[0.2, 0.9]).reach == (0.2, 0.9)
    with pytest.raises(ValueError, match=r"reach \(0.9, 0.2\) is not a range"):
        _two_joints(reach=(0.9, 0.2))
    with pytest.raises(ValueError, match="base_radius -0.1 is below 0"):
        _two_joints(base_radius=-0.1)
