"""The drake-tamp blocks-world importer (tamp/domains/stack/drake_tamp.py) at the dict level: small files of
our own written in their format convert to our stacking schema (centres from bottoms, `on` from on-table /
on-block, at_pose from atworldpose) with their Panda at its base (or our UR5 in its place), are recognised by their
keys, name what the arm cannot reach, and a malformed file is one ProblemError line naming file and field."""
import math
from pathlib import Path

import pytest

from tamp.domains.stack import drake_tamp as dt
from tamp.yaml_read import ProblemError, read_yaml

# Two blocks stacked on the +x table, a blocker beside them, one block on the -y table; the goal moves the
# stack to the -x table, reversed, and puts the blocker back where it stands. Aliases as their writer emits.
STACKED = """\
arms:
  panda: {X_WB: [0, 0, 0, 0, 0, 0], hand_name: hand, panda_name: panda}
directive: directives/one_arm_blocks_world.yaml
planning_directive: directives/one_arm_blocks_world.yaml
main_links: {blue_table: base_link, green_table: base_link, purple_table: base_link, red_table: base_link}
surfaces: {blue_table: [base_link], green_table: [base_link], purple_table: [base_link], red_table: [base_link]}
run_attr: {buffer_radius: 0, max_goal_stack: 3, max_start_stack: 2, num_blockers: 1, num_blocks: 3, type: test}
objects:
  block1:
    X_WO: [0.55, 0.05, 0.371, 0.0, 0.0, 0.3]
    main_link: base_link
    on-block: block0
    path: models/blocks_world/sdf/block1.sdf
  block0:
    X_WO: [0.55, 0.05, 0.325, 0.0, 0.0, 6.5]
    main_link: base_link
    on-table: [red_table, base_link]
    path: models/blocks_world/sdf/block0.sdf
  blocker0:
    X_WO: &pose [0.6, -0.1, 0.325, 0.0, 0.0, 0.0]
    main_link: base_link
    on-table: [red_table, base_link]
    path: models/blocks_world/sdf/blocker_block.sdf
  green_block0:
    X_WO: [0.05, -0.55, 0.325, 0.0, 0.0, 0.0]
    main_link: base_link
    on-table: [purple_table, base_link]
    path: models/blocks_world/sdf/green_block.sdf
goal:
- and
- [on-table, block1, [blue_table, base_link]]
- [on-block, block0, block1]
- [on-block, green_block0, block0]
- [atworldpose, blocker0, *pose]
"""


def write(tmp_path: Path, text: str, name: str = "2_1_3_7.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def load(tmp_path: Path, text: str) -> tuple[dict, Path]:
    path = write(tmp_path, text)
    return read_yaml(path), path


def test_converts_to_our_schema(tmp_path):
    data, path = load(tmp_path, STACKED)
    ours = dt.convert(data, path)
    assert ours["name"] == "2_1_3_7" and ours["domain"] == "stack"
    assert ours["robot"] == {"model": "panda", "base": [0, 0, 0, 0]}  # their arm, at their X_WB
    assert dt.convert(data, path, robot="ur5")["robot"] == {"model": "ur5"}  # ours in their place, from its home
    assert ours["episode_time_limit_s"] == dt.EPISODE_TIME_LIMIT_S  # their plans of many moves run minutes
    tables = {s["name"]: s for s in ours["surfaces"]}
    assert set(tables) == set(dt.TABLES)
    assert tables["red_table"]["center_xy"] == [0.6, 0.0] and tables["red_table"]["top_z"] == 0.325
    assert tables["green_table"]["yaw"] == pytest.approx(math.pi / 2)
    blocks = {b["name"]: b for b in ours["blocks"]}
    names = [b["name"] for b in ours["blocks"]]
    assert names.index("block0") < names.index("block1")  # the block below comes first
    assert blocks["block1"]["on"] == "block0" and blocks["block0"]["on"] == "red_table"
    assert blocks["block0"]["position"] == [0.55, 0.05] and blocks["block0"]["size"] == dt.BLOCK_SIZE
    assert blocks["block0"]["yaw"] == pytest.approx(6.5 - 2 * math.pi)  # wrapped
    assert blocks["blocker0"]["size"] == [0.045, 0.045, 0.1] and blocks["blocker0"]["color"] == "grey"
    assert blocks["green_block0"]["color"] == "green" and blocks["green_block0"]["on"] == "purple_table"
    assert ours["goal"]["on"] == [["block1", "blue_table"], ["block0", "block1"], ["green_block0", "block0"]]
    (pose,) = ours["goal"]["at_pose"]
    assert pose["object"] == "blocker0" and pose["position"] == pytest.approx([0.6, -0.1, 0.325 + 0.05])


def test_centres_are_bottoms_plus_half_heights(tmp_path):
    data, path = load(tmp_path, STACKED)
    centres = dt.object_centres(dt.convert(data, path))
    assert centres["block0"][2] == pytest.approx(0.325 + 0.0225)
    assert centres["block1"][2] == pytest.approx(0.325 + 0.045 + 0.0225)  # on block0's top (their 1 mm gap dropped)
    assert centres["blocker0"][2] == pytest.approx(0.325 + 0.05)


def test_goal_stack_height_and_run_attr(tmp_path):
    data, path = load(tmp_path, STACKED)
    imported = dt.import_data(data, path)
    assert imported.goal_stack == 3 and imported.run_attr["max_goal_stack"] == 3
    assert imported.unreachable == ()


def test_a_single_fact_goal_is_read_too(tmp_path):
    data, path = load(tmp_path, STACKED)
    data["goal"] = ["on-block", "block0", "block1"]
    assert dt.convert(data, path)["goal"] == {"on": [["block0", "block1"]]}


def test_detects_their_files_only(tmp_path):
    data, _ = load(tmp_path, STACKED)
    assert dt.is_drake_tamp(data)
    assert dt.is_drake_tamp({"objects": {}, "arms": {}})
    assert not dt.is_drake_tamp({"domain": "stack", "objects": {}, "arms": {}})
    assert not dt.is_drake_tamp({"blocks": [], "goal": {"on": []}})
    assert not dt.is_drake_tamp({"objects": {}})  # `objects` alone is no mark of theirs
    assert not dt.is_drake_tamp(None) and not dt.is_drake_tamp([1, 2])
    assert not dt.is_drake_tamp(read_yaml(Path(__file__).parents[4] / "problems" / "stack_obstacle.yaml"))


def test_names_what_the_ur5_cannot_reach(tmp_path):
    # block0 on the far corner of the +x table (0.88 m from the base), and a 6-high stack's top
    far = STACKED.replace("X_WO: [0.55, 0.05, 0.325, 0.0, 0.0, 6.5]", "X_WO: [0.79, 0.36, 0.325, 0.0, 0.0, 6.5]")
    far = far.replace("X_WO: [0.55, 0.05, 0.371, 0.0, 0.0, 0.3]", "X_WO: [0.79, 0.36, 0.371, 0.0, 0.0, 0.3]")
    data, path = load(tmp_path, far)
    imported = dt.import_data(data, path, robot="ur5")
    assert [name for name, _ in imported.unreachable] == ["block0", "block1"]
    assert all("0.87 m from the base" in reason and "UR5's reach" in reason for _, reason in imported.unreachable)
    panda = dt.import_data(data, path).unreachable  # their arm, at its base: as far out of its reach
    assert [name for name, _ in panda] == ["block0", "block1"] and all("Panda's reach" in r for _, r in panda)
    ours, notes = dt.IMPORTER.load(data, str(path), "ur5")
    assert len(notes) == 1 and "\n" not in notes[0] and "block0" in notes[0] and "block1" in notes[0]
    assert ours == imported.data  # still converted: a benchmark counts it apart


def test_a_block_whose_grasp_is_reached_but_not_the_rise_above_it_is_named():
    # the top of a six-high start stack 0.54 m out (their stacking 7_0_6_15): the arm reaches its centre from
    # above, but not 2 cm higher, where a pick's approach and lift must pass
    ours = {"surfaces": [{"name": "green_table", "top_z": 0.325}], "goal": {},
            "blocks": [{"name": f"b{i}", "size": 0.045, "position": [0.304, 0.448], "yaw": -1.981,
                        "on": "green_table" if i == 0 else f"b{i - 1}"} for i in range(6)]}
    x, y, z, yaw = dt.object_centres(ours)["b5"]
    assert dt._reachable((x, y, z), yaw) and not dt._reachable((x, y, z + 0.02), yaw)
    (name, reason), = dt.unreachable(ours)
    assert name == "b5" and "rise 20 mm" in reason


def test_an_unreachable_goal_pose_is_named(tmp_path):
    data, path = load(tmp_path, STACKED)
    data["goal"][4][2] = [0.0, 0.95, 0.325, 0.0, 0.0, 0.0]
    (name, reason), = dt.unreachable(dt.convert(data, path))
    assert name == "blocker0" and reason.startswith("goal centre")


@pytest.mark.parametrize("edit, field, words", [
    (lambda d: d.pop("objects"), "objects", "missing required key"),
    (lambda d: d.update(extra=1), "extra", "unknown key"),
    (lambda d: d["objects"]["block0"].pop("X_WO"), "objects.block0.X_WO", "missing required key"),
    (lambda d: d["objects"]["block0"].update(X_WO=[0.5, 0.0, 0.325]), "objects.block0.X_WO", "6 numbers"),
    (lambda d: d["objects"]["block0"]["X_WO"].__setitem__(3, 0.5), "objects.block0.X_WO", "upright"),
    (lambda d: d["objects"]["block0"].update({"on-table": ["kitchen_table", "base_link"]}),
     "objects.block0.on-table[0]", "unknown table"),
    (lambda d: d["objects"]["block0"].update({"on-block": "block1"}), "objects.block0", "exactly one of"),
    (lambda d: d["objects"]["block1"].update({"on-block": "block9"}), "objects.block1.on-block", "unknown block"),
    (lambda d: d["objects"]["block1"]["X_WO"].__setitem__(2, 0.5), "objects.block1.X_WO", "not on 'block0'"),
    (lambda d: d["objects"]["block0"]["X_WO"].__setitem__(0, -0.6), "objects.block0.X_WO", "is not over"),
    (lambda d: d["goal"].append(["holding", "block0"]), "goal[5][0]", "unknown predicate"),
    (lambda d: d["goal"].append(["on-block", "block7", "block0"]), "goal[5][1]", "unknown object"),
    (lambda d: d["goal"].append(["on-table", "block0"]), "goal[5]", "expected [on-table, object"),
    (lambda d: d.update(goal="block0 on block1"), "goal", "expected a goal fact"),
    (lambda d: d["surfaces"].update(attic=["base_link"]), "surfaces.attic", "unknown table"),
])
def test_malformed_files_are_one_line(tmp_path, edit, field, words):
    data, path = load(tmp_path, STACKED)
    edit(data)
    with pytest.raises(ProblemError) as err:
        dt.convert(data, path)
    assert err.value.field == field and words in err.value.message
    assert str(err.value).startswith(f"{path}: {field}: ") and "\n" not in str(err.value)


def test_a_loop_of_blocks_is_refused(tmp_path):
    data, path = load(tmp_path, STACKED)
    data["objects"]["block0"] = {**data["objects"]["block0"], "X_WO": [0.55, 0.05, 0.417, 0, 0, 0]}
    del data["objects"]["block0"]["on-table"]
    data["objects"]["block0"]["on-block"] = "block1"
    data["objects"]["block1"]["X_WO"] = [0.55, 0.05, 0.371, 0, 0, 0]
    with pytest.raises(ProblemError, match=r"objects\.block1\.on-block: blocks rest on each other in a loop: "
                                           "block1 on block0 on block1"):
        dt.convert(data, path)


def test_load_problem_dispatches_on_the_format(tmp_path, monkeypatch):
    """load_problem hands a file of theirs to the importer (auto or named) and ours to our schema; the
    converted dict is what the stacking schema parses (until it reads `surfaces`, it is captured here)."""
    import tamp.problem as problem_module

    seen = []
    monkeypatch.setattr(problem_module, "problem_from_dict", lambda data, source, seed, split: seen.append(data))
    path = write(tmp_path, STACKED)
    problem_module.load_problem(path)
    problem_module.load_problem(path, format="drake-tamp")
    assert seen[0] == seen[1] == dt.convert(read_yaml(path), path)
    problem_module.load_problem(path, format="ours")
    assert seen[2] == read_yaml(path)  # read as ours: the stacking schema will name the unknown keys
    with pytest.raises(ValueError, match="unknown problem format"):
        problem_module.load_problem(path, format="pddl")


def test_the_cli_takes_a_format(tmp_path):
    """--format ours reads their file as ours: one line naming their key our schema does not know."""
    from tamp.solve import main

    path = write(tmp_path, STACKED)
    with pytest.raises(ProblemError, match=r": arms: unknown key 'arms'"):
        main([str(path), "--format", "ours", "--quiet"])
    with pytest.raises(SystemExit) as exit_:
        main([str(path), "--format", "pddl"])
    assert exit_.value.code == 2


def test_their_file_loads_through_load_problem(tmp_path):
    from tamp.problem import import_notes, load_problem

    path = write(tmp_path, STACKED)
    problem = load_problem(path)
    assert problem.domain == "stack" and problem.extras["format"] == "drake-tamp" and import_notes(problem) == ()
    blocks = {b.name: b for b in problem.blocks}
    assert blocks["block0"].position == pytest.approx((0.55, 0.05, 0.325 + 0.0225))
    assert blocks["block1"].position == pytest.approx((0.55, 0.05, 0.325 + 0.045 + 0.0225))
    assert blocks["blocker0"].position[2] == pytest.approx(0.325 + 0.05)
    assert {("block1", "blue_table"), ("block0", "block1"), ("green_block0", "block0")} <= set(problem.goal.on)
    assert load_problem(path, format="drake-tamp") == problem


def test_a_small_file_of_theirs_solves_and_verifies_in_physics(tmp_path):
    import yaml

    from tamp.solve import main

    data, _ = load(tmp_path, STACKED)
    for name in ("blocker0", "green_block0"):
        del data["objects"][name]
    data["goal"] = ["and", ["on-block", "block0", "block1"], ["on-table", "block1", ["red_table", "base_link"]]]
    data["objects"]["block1"] = {"X_WO": [0.55, -0.1, 0.325, 0, 0, 0], "main_link": "base_link",
                                 "on-table": ["red_table", "base_link"], "path": "models/blocks_world/sdf/block1.sdf"}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main([str(path), "--sampler", "geometric", "--quiet"]) == 0


def test_their_arm_base_is_ours_and_a_tilted_one_is_refused(tmp_path):
    moved = STACKED.replace("X_WB: [0, 0, 0, 0, 0, 0]", "X_WB: [0.1, -0.2, 0.0, 0, 0, 1.5]")
    data, path = load(tmp_path, moved)
    assert dt.convert(data, path)["robot"] == {"model": "panda", "base": [0.1, -0.2, 0.0, 1.5]}
    data, path = load(tmp_path, STACKED.replace("X_WB: [0, 0, 0, 0, 0, 0]", "X_WB: [0, 0, 0, 0.2, 0, 0]"))
    with pytest.raises(ProblemError, match=r"arms.panda.X_WB: the arm.s base must stand upright"):
        dt.convert(data, path)
