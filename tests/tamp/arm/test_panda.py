"""tamp.arm.panda: the closed-form FK is the model's TCP frame, and IK offers every distinct solution within
Franka's limits, each reaching the pose, nearest the given configuration first."""
import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from tamp.arm import panda
from tamp.robot import robot_description
from tamp.errors import ParameterError


@pytest.fixture(scope="module")
def model():
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(panda.DESCRIPTION.model_file))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(panda.DESCRIPTION.base_link))
    plant.Finalize()
    return plant, plant.CreateDefaultContext()


def _model_tcp(model, q):
    plant, ctx = model
    x = np.zeros(plant.num_positions())
    x[:7] = q
    plant.SetPositions(ctx, x)
    return plant.CalcRelativeTransform(ctx, plant.world_frame(),
                                       plant.GetFrameByName(panda.DESCRIPTION.tcp_frame)).GetAsMatrix4()


def test_forward_kinematics_is_the_model_tcp_frame(model):
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(panda.JOINT_LOWER, panda.JOINT_UPPER)
        assert np.allclose(panda.tcp_forward(q), _model_tcp(model, q), atol=1e-9)


def test_every_ik_solution_reaches_the_pose_within_the_limits_nearest_first():
    rng = np.random.default_rng(1)
    base = np.eye(4)
    base[:3, 3] = [0.1, -0.2, 0.05]
    recovered = offered = 0
    for _ in range(20):
        q = rng.uniform(panda.JOINT_LOWER, panda.JOINT_UPPER)
        X = panda.tcp_forward(q, base)
        sols = panda.tcp_inverse(X, base, q_near=q)
        offered += len(sols)
        recovered += bool(np.allclose(sols[0], q, atol=1e-6))  # q itself, found at its own seventh joint
        for s in sols:
            assert panda.within_limits(s) and np.allclose(panda.tcp_forward(s, base), X, atol=1e-7)
        dist = [np.linalg.norm(s - q) for s in sols]
        assert dist == sorted(dist)
        assert min(np.max(np.abs(a - b)) for i, a in enumerate(sols) for b in sols[i + 1:]) > panda.DISTINCT
    assert offered > 4 * 20  # the sweep of the seventh joint offers more than one joint-7 value's four
    assert recovered >= 15  # the closed form misses some branches (172 of 200 random configurations found)


def test_an_unreachable_pose_has_no_solution():
    X = np.eye(4)
    X[:3, 3] = [2.0, 0.0, 0.3]
    assert panda.tcp_inverse(X) == []


def test_the_arms_are_found_by_name_and_an_unknown_one_is_a_parameter_error():
    assert robot_description("Panda") is panda.DESCRIPTION and robot_description("ur5").dof == 6
    with pytest.raises(ParameterError, match="robot: unknown robot 'kuka'; the shipped arms are panda, ur5"):
        robot_description("kuka")


def test_the_base_keep_out_holds_link0s_collision_mesh():
    """panda_link0's mesh (the base's collision geometry) lies inside the description's keep-out cylinder."""
    mesh = panda.DESCRIPTION.model_file.parent / "meshes" / "link0.obj"
    v = np.array([[float(x) for x in line.split()[1:4]] for line in mesh.read_text().splitlines()
                  if line.startswith("v ")])
    assert np.hypot(v[:, 0], v[:, 1]).max() <= panda.DESCRIPTION.base_radius
    assert panda.DESCRIPTION.base_z[0] - 1e-4 <= v[:, 2].min() and v[:, 2].max() <= panda.DESCRIPTION.base_z[1] + 1e-4
    assert panda.DESCRIPTION.reach == (0.25, 0.805)  # Franka's published 855 mm less the UR5's 50 mm margin
