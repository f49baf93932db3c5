"""tamp.scene_id: a scene's content hash is the same for the sampled problem and its scene file, and differs
when anything in the scene moves."""
import yaml

from tamp.problem import load_problem, problem_from_dict
from tamp.scene_id import scene_record
from tamp.solver import write_scene


def test_a_scene_file_hashes_as_the_scene_it_was_written_from(tmp_path):
    sampled = load_problem("stack_obstacle", seed=3)
    path = write_scene(sampled, tmp_path / "scene.yaml")
    a, b = scene_record(load_problem(path, seed=99)), scene_record(sampled)  # a scene file samples nothing
    assert (a["hash"], a["objects"]) == (b["hash"], b["objects"])


def test_the_hash_changes_with_the_scene_not_with_its_name(tmp_path):
    here = scene_record(load_problem("stack_obstacle", seed=3))
    assert scene_record(load_problem("stack_obstacle", seed=4))["hash"] != here["hash"]
    data = yaml.safe_load(write_scene(load_problem("stack_obstacle", seed=3), tmp_path / "s.yaml").read_text())
    data["name"] = "renamed"
    assert scene_record(problem_from_dict(data, "renamed.yaml"))["hash"] == here["hash"]
    data["blocks"][0]["position"][0] += 0.001  # one block 1 mm to the side
    assert scene_record(problem_from_dict(data, "moved.yaml"))["hash"] != here["hash"]


def test_navigation_scenes_are_recorded_too():
    record = scene_record(load_problem("navigate", seed=0))
    assert record["hash"].startswith("sha256:") and record["objects"]
