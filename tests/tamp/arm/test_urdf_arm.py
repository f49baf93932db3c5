"""tamp.arm.urdf_arm: a user's own arm from its URDF (the Panda's file as the worked example) has the file's joints
and limits, FK equal to the closed form, IK solutions that reach the pose, and a problem file can name it."""
from pathlib import Path

import numpy as np
import pytest

from tamp.arm import panda
from tamp.arm.urdf_arm import description_from_urdf
from tamp.problem import load_problem
from tamp.robot import register_robot, robot_description
from tamp.errors import ParameterError
from tamp.yaml_read import ProblemError

ROOT = Path(__file__).resolve().parents[3]
FINGERS = dict(finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
               finger_bodies=("panda_leftfinger", "panda_rightfinger"))


@pytest.fixture(scope="module")
def mine():
    return description_from_urdf(panda.DESCRIPTION.model_file, base_link="panda_link0", tcp_frame="panda_hand_tcp",
                                 name="my_panda", **FINGERS)


def test_the_joints_and_limits_are_the_files(mine):
    assert mine.joint_names == panda.JOINT_NAMES and mine.dof == 7
    assert np.allclose(mine.lower, panda.JOINT_LOWER) and np.allclose(mine.upper, panda.JOINT_UPPER)
    assert np.allclose(mine.max_velocity, panda.MAX_VELOCITY) and mine.gripper.max_opening == pytest.approx(0.08)


def test_fk_is_the_closed_forms_and_ik_reaches_the_pose(mine):
    base = np.eye(4)
    base[:3, 3] = [0.2, 0.1, 0.0]
    q = panda.HOME + 0.1
    X = mine.forward(q, base)
    assert np.allclose(X, panda.tcp_forward(q, base), atol=1e-12)
    sols = mine.inverse(X, base, q_near=panda.HOME)
    assert sols and all(mine.within_limits(s) and np.allclose(mine.forward(s, base), X, atol=1e-5) for s in sols)


def test_where_blocks_may_stand_follows_from_the_model(mine):
    """The base's keep-out holds the base link's collision geometry (the Panda's link0 mesh, the UR5's cylinder, the
    one its description gives), and the reach band runs out to the chain's length: past Franka's published 855 mm."""
    from tamp.arm import ur5

    assert mine.base_radius == pytest.approx(0.1546, abs=1e-4) and mine.base_z == pytest.approx((0.0, 0.14), abs=1e-4)
    assert mine.base_radius <= panda.DESCRIPTION.base_radius and mine.base_z[1] <= panda.DESCRIPTION.base_z[1] + 1e-4
    assert mine.reach[0] == 0.0 and 0.855 < mine.reach[1] == pytest.approx(1.0897, abs=1e-3)
    theirs = description_from_urdf(ur5.DESCRIPTION.model_file, base_link="base_link", tcp_frame="tool_tcp")
    assert theirs.base_radius == pytest.approx(ur5.BASE_RADIUS) and theirs.base_z == pytest.approx(ur5.BASE_Z)
    given = description_from_urdf(ur5.DESCRIPTION.model_file, base_link="base_link", tcp_frame="tool_tcp",
                                  reach=(0.25, 0.8), base_keepout=(0.1, (0.0, 0.1)))
    assert given.reach == (0.25, 0.8) and given.base_radius == 0.1 and given.base_z == (0.0, 0.1)


def test_a_registered_arm_is_found_by_name_and_a_shipped_name_cannot_be_taken(mine):
    register_robot("My_Panda", mine)
    assert robot_description("my_panda") is mine
    with pytest.raises(ParameterError, match="'ur5' is a shipped arm's name"):
        register_robot("ur5", mine)


def _scene(tmp_path, urdf: str) -> Path:
    text = (ROOT / "problems/stack_obstacle.yaml").read_text().replace(
        "robot:\n  start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]\n", f"robot:\n  urdf:\n{urdf}")
    text = text.replace("  start_q_jitter: 0.25\n  start_gripper: 0.085\n", "")
    (tmp_path / "p.yaml").write_text(text)
    return tmp_path / "p.yaml"


def test_a_problem_file_names_its_own_urdf(tmp_path):
    urdf = (f"    path: {panda.DESCRIPTION.model_file}\n    base_link: panda_link0\n    tcp_frame: panda_hand_tcp\n"
            f"    finger_joints: [panda_finger_joint1, panda_finger_joint2]\n"
            f"    finger_bodies: [panda_leftfinger, panda_rightfinger]\n    home: {panda.HOME.tolist()}\n")
    problem = load_problem(_scene(tmp_path, urdf))
    assert problem.robot.startswith("urdf:") and np.allclose(problem.start_q, panda.HOME)
    from tamp.registry import domain_of

    world = domain_of(problem).make_world(problem, render=False)
    assert world.joint_names == panda.JOINT_NAMES and world.collision_free(panda.HOME, world.initial_state())


def test_a_missing_urdf_or_link_is_one_line_naming_the_key(tmp_path):
    with pytest.raises(ProblemError, match=r"robot.urdf.path: no such file: .*nowhere.urdf"):
        load_problem(_scene(tmp_path, "    path: nowhere.urdf\n    base_link: a\n    tcp_frame: b\n"))
    bad = f"    path: {panda.DESCRIPTION.model_file}\n    base_link: panda_link0\n    tcp_frame: no_such_frame\n"
    with pytest.raises(ProblemError, match=r"robot.urdf: .*panda.urdf: .*no_such_frame") as err:
        load_problem(_scene(tmp_path, bad))
    assert "\n" not in str(err.value)
