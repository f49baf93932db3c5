"""envelope: how a scene lies outside a learned model's training worlds, the camera's view included."""
from tamp.domains.stack.envelope import differences, out_of_view
from tamp.problem import load_problem, problem_from_dict

SCENE = {
    "name": "view",
    "robot": {"start_q": [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]},
    "blocks": [{"name": "red", "position": [-0.46, 0.12]}, {"name": "blue", "position": [-0.46, 0.0]},
               {"name": "green", "position": [-0.3, 0.5]}],
    "goal": {"on": ["red", "blue"]},
}


def test_the_blocks_the_camera_cannot_see_are_named():
    problem = problem_from_dict(SCENE, source="view")
    assert out_of_view(problem) == ["green"]  # beside the robot, outside the image
    assert out_of_view(load_problem("stack_obstacle")) == []  # the training scene: every block in view
    note = differences(["stack_obstacle"], problem)
    assert any(d.startswith("out of the camera's view") and d.endswith(": green") for d in note)
