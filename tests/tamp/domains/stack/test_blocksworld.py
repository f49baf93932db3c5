"""Blocks worlds (issue 29): named surfaces around the robot, start stacks, box blockers, goals on a
surface and at a pose; parsed, written back, planned symbolically and geometrically, verified in physics."""
import copy
import math
from pathlib import Path

import numpy as np
import pytest

from tamp.domains.stack import facts, options
from tamp.domains.stack.problem import parse_stack
from tamp.domains.stack.problem_write import scene_data
from tamp.domains.stack.types import AT_POSE_TOL_M
from tamp.problem import load_problem, problem_from_dict
from tamp.yaml_read import ProblemError

ROOT = Path(__file__).resolve().parents[4]
EXAMPLE = ROOT / "problems" / "blocksworld_example.yaml"
START_Q = [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]
TABLES = [
    {"name": "table_px", "size": [0.4, 0.75, 0.05], "center_xy": [0.6, 0.0], "top_z": 0.325},
    {"name": "table_nx", "size": [0.4, 0.75, 0.05], "center_xy": [-0.6, 0.0], "top_z": 0.325},
    {"name": "table_py", "size": [0.4, 0.75, 0.05], "center_xy": [0.0, 0.6], "top_z": 0.325, "yaw": math.pi / 2},
    {"name": "table_ny", "size": [0.4, 0.75, 0.05], "center_xy": [0.0, -0.6], "top_z": 0.325, "yaw": math.pi / 2},
]
BLOCKER = [0.045, 0.045, 0.1]


def world(blocks, goal, **extra) -> dict:
    if isinstance(blocks, list):
        blocks = [{"color": "grey", **b} for b in blocks]
    return {"surfaces": copy.deepcopy(TABLES), "robot": {"start_q": START_Q}, "blocks": blocks, "goal": goal, **extra}


def error(data) -> str:
    with pytest.raises(ProblemError) as info:
        problem_from_dict(data, "<w>")
    return str(info.value)


def test_the_example_parses_a_start_stack_a_blocker_and_surfaces():
    p = load_problem(EXAMPLE, 0)
    assert [s.name for s in p.surfaces] == ["table_px", "table_nx", "table_py", "table_ny"]
    blue, green, red, blocker = p.blocks
    assert green.position[:2] == blue.position[:2] == red.position[:2]
    assert math.isclose(blue.position[2], 0.325 + 0.0225) and math.isclose(red.position[2], 0.325 + 5 * 0.0225)
    assert blocker.dims == (0.045, 0.045, 0.1) and math.isclose(blocker.position[2], 0.375) and not blocker.is_cube
    assert ("red", "table_py") in p.goal.on and p.surface_names == tuple(s.name for s in p.surfaces)


def test_scene_out_round_trips_surfaces_boxes_stacks_and_goals():
    data = world([{"name": "a", "size": 0.045, "on": "table_px", "position": [0.55, 0.1]},
                  {"name": "b", "size": 0.045, "on": "a"},
                  {"name": "blocker", "size": BLOCKER, "on": "table_px", "position": [0.55, -0.1], "yaw": 0.3}],
                 {"on": [["b", "table_py"]], "at_pose": [{"object": "blocker", "position": [0.55, -0.1, 0.375],
                                                          "yaw": 0.3}]})
    p = parse_stack(data, "<w>", 0)
    back = parse_stack(scene_data(p), "<w>", 0)
    assert (back.blocks, back.surfaces, back.goal, back.obstacles) == (p.blocks, p.surfaces, p.goal, p.obstacles)
    assert back.surface_names == p.surface_names != ()
    assert "table" not in scene_data(p)


def test_the_table_key_with_surfaces_is_the_surface_named_table():
    data = world([{"name": "a", "on": "table", "position": [-0.4, 0.0]}], {"on": [["a", "table_px"]]},
                 table={"center_xy": [-0.4, 0.0], "size": [0.4, 0.4, 0.05]})
    p = parse_stack(data, "<w>", 0)
    assert p.surfaces[0].name == "table" and len(p.surfaces) == 5 and math.isclose(p.blocks[0].position[2], 0.025)


@pytest.mark.parametrize("blocks, goal, message", [
    ([{"name": "a", "on": "nowhere", "position": [0.6, 0]}], {"on": [["a", "table_px"]]},
     "blocks[0].on: unknown 'on' target 'nowhere'"),
    ([{"name": "a", "on": "b"}, {"name": "b", "on": "a"}], {"on": [["a", "table_px"]]}, "form a cycle"),
    ([{"name": "x", "size": BLOCKER, "on": "table_px", "position": [0.6, 0]}, {"name": "a", "on": "x"}],
     {"on": [["a", "table_px"]]}, "a box (a blocker) is no support"),
    ([{"name": "a", "on": "table_px", "position": [0.1, 0.1]}], {"on": [["a", "table_py"]]},
     "blocks[0].position: (0.1, 0.1) is off surface 'table_px'"),
    ([{"name": "a", "position": [0.1, 0.1]}], {"on": [["a", "table_py"]]}, "no surface under (0.1, 0.1)"),
    ([{"name": "a", "on": "table_px", "position": [0.6, 0, 0.4]}], {"on": [["a", "table_py"]]}, "give [x, y] with 'on'"),
    ([{"name": "a", "on": "table_px", "position": [0.6, 0]}],
     {"at_pose": [{"object": "a", "position": [0.6, 0.0, 0.5]}]}, "rests on no surface"),
    ([{"name": "a", "on": "table_px", "position": [0.6, 0]}], {"on": [["a", "sofa"]]}, "unknown block 'sofa'"),
])
def test_bad_blocks_world_input_is_one_line_naming_the_field(blocks, goal, message):
    text = error(world(blocks, goal))
    assert message in text and "\n" not in text


def test_a_block_overhanging_a_table_edge_with_its_centre_on_it_stands():
    """As near the tables' edges of drake-tamp's sets: the centre of mass over the surface is what holds it."""
    p = parse_stack(world([{"name": "a", "on": "table_px", "position": [0.79, 0.0]}], {"on": [["a", "table_py"]]}),
                    "<w>", 0)
    assert p.blocks[0].position[0] + p.blocks[0].size / 2 > 0.8  # past the edge at x = 0.8


def test_a_block_distribution_needs_the_table():
    data = world({"colors": ["red"], "spots": [[0.6, 0.0]]}, {"any_stack": 2})
    assert "with 'surfaces' and no 'table', list the blocks" in error(data)


def test_ten_movable_objects_load_and_plan_symbolically():
    pytest.importorskip("unified_planning")
    from tamp.domains.stack.pddl import pddl_model
    from tamp.pddl.planner import SkeletonPlanner
    from tamp.domains.stack.world import World

    blocks = [{"name": f"b{i}", "size": 0.045, "on": "table_px" if i % 3 == 0 else f"b{i - 1}",
               "position": [0.5 + 0.1 * (i // 3 % 2), -0.2 + 0.15 * (i // 3)]} for i in range(8)]
    for i in range(8):
        if i % 3:
            del blocks[i]["position"]
    blocks += [{"name": f"blocker{i}", "size": BLOCKER, "on": "table_nx", "position": [-0.5, -0.1 + 0.2 * i]}
               for i in range(2)]
    p = parse_stack(world(blocks, {"on": [["b0", "b7"], ["b7", "table_py"]]}), "<w>", 0)
    assert len(p.blocks) == 10
    vocab = options.label_vocabulary(p.possible_blocks, p.surface_names)
    assert len(vocab) == 1 + 10 * 9 + 4 * 5 and len(set(vocab)) == len(vocab)
    s = facts.symbolic_state(World(p, render=False), World(p, render=False).initial_state())
    model = pddl_model(p)
    skeleton = SkeletonPlanner(model, model.facts(s)).plan([])
    for step in skeleton:
        s = options.apply(s, step.option)
    assert options.goal_reached(s, p.goal)


def test_symbolic_model_of_surfaces_unstacking_and_at_pose():
    from tamp.domains.stack.world import World

    p = load_problem(EXAMPLE, 0)
    w = World(p, render=False)
    state = w.initial_state()
    s = facts.symbolic_state(w, state)
    assert s.on == {("green", "blue"), ("red", "green")} and s.on_surface == {("blue", "table_nx"),
                                                                             ("blocker0", "table_nx")}
    assert options.legal_actions(s) == [options.Action("pick", "red"), options.Action("pick", "blocker0")]
    held = options.apply(s, options.Action("pick", "red"))  # unstack from the start stack
    places = options.legal_actions(held)
    assert options.Action("place", "red", "blocker0") not in places  # nothing stands on a box
    assert {a.target for a in places} >= {"green", "table_px", "table_nx", "table_py", "table_ny"}
    assert options.Action("place", "red", "table_py").labels()[0] == "place(on=table_py):align_with_stack"
    # at_pose: read off the geometry (1 cm, 0.1 rad), and symbolically done when placed on the pose's surface
    goal = {"at_pose": [{"object": "blocker0", "position": [-0.5, -0.1, 0.375]}]}
    data = world([{"name": "blocker0", "size": BLOCKER, "on": "table_nx", "position": [-0.5, -0.1]}], goal)
    q = parse_stack(data, "<w>", 0)
    wq = World(q, render=False)
    start = wq.initial_state()
    assert options.goal_reached(facts.symbolic_state(wq, start), q.goal)
    moved = dict(start.object_poses)
    moved["blocker0"] = np.array(moved["blocker0"])
    moved["blocker0"][0, 3] += 2 * AT_POSE_TOL_M
    off = facts.symbolic_state(wq, type(start)(q=start.q, gripper=start.gripper, object_poses=moved))
    assert not options.goal_reached(off, q.goal) and options.goal_progress(off, q.goal) == 0.0
    back = options.apply(options.apply(off, options.Action("pick", "blocker0")),
                         options.Action("place", "blocker0", "table_nx"))
    assert options.goal_reached(back, q.goal)


def test_problems_from_before_surfaces_keep_their_symbolic_model():
    for name in ("stack_obstacle", "tower3", "explicit_scene", "stack_random"):
        p = load_problem(name, 0)
        assert p.surface_names == () and not p.surfaces and "surfaces_in_play" not in p.extras
        assert options.label_vocabulary(p.possible_blocks, p.surface_names) == options.label_vocabulary(p.possible_blocks)
        assert "surfaces" not in scene_data(p)
    # the label order the shipped grid model's 37 outputs are indexed by, as it was before surfaces
    vocab = options.label_vocabulary(load_problem("stack_obstacle", 0).possible_blocks)
    assert len(vocab) == 37 and vocab[:6] == ("none", "pick(red):align", "pick(red):grasp", "pick(red):close_gripper",
                                               "pick(red):lift", "pick(blue):align")
    assert vocab[16:19] == ("pick(green):lift", "place(on=red):align_with_stack", "place(on=red):add_to_stack")
    assert vocab[-1] == "place(on=green):done" and not any("table" in label for label in vocab)


def _solve(problem, verify="kinematic"):
    pytest.importorskip("unified_planning")
    from tamp.solver import solve

    return solve(problem, "geometric", seed=0, search="pddl", verify=verify, max_iterations=60)


def test_a_blocker_on_a_block_is_moved_out_of_the_way():
    data = world([{"name": "a", "size": 0.045, "on": "table_nx", "position": [-0.5, 0.1]},
                  {"name": "blocker", "size": BLOCKER, "on": "a"},
                  {"name": "b", "size": 0.045, "on": "table_nx", "position": [-0.5, -0.1]}],
                 {"on": [["b", "a"]]})
    r = _solve(parse_stack(data, "<w>", 0))
    assert r.success, r.reason
    options_run = [s.action for s in r.plan.steps]
    assert str(options_run[0]) == "pick(blocker)" and any(str(a) == "place(b,on=a)" for a in options_run)


def test_an_at_pose_goal_puts_the_object_back_at_its_pose():
    pose = [-0.45, 0.15, 0.3475]
    data = world([{"name": "a", "size": 0.045, "on": "table_nx", "position": [-0.55, -0.1]},
                  {"name": "b", "size": 0.045, "on": "table_nx", "position": [-0.5, 0.05]}],
                 {"on": [["b", "table_py"]], "at_pose": [{"object": "a", "position": pose, "yaw": 0.0}]})
    r = _solve(parse_stack(data, "<w>", 0))
    assert r.success, r.reason
    final = r.frames[-1][1].object_poses["a"]
    assert np.linalg.norm(final[:3, 3] - pose) <= AT_POSE_TOL_M


def test_a_start_stack_of_three_is_rebuilt_in_reverse_on_another_table_in_physics():
    """The example: red-green-blue on table_nx (and a blocker) becomes blue-green-red on table_py."""
    r = _solve(load_problem(EXAMPLE, 0), verify="physics")
    assert r.success, r.reason
    assert r.verification["kind"] == "physics" and r.verification["verdict"] == "verified"
    z = {n: (P["xyz"][2] if isinstance(P, dict) else P[2, 3]) for n, P in r.verification["final_block_poses"].items()}
    assert z["red"] < z["blue"] < z["green"]


@pytest.mark.parametrize("name", ["stack_obstacle-0", "tower3-0"])
def test_problems_from_before_surfaces_keep_their_plans(name):
    """The plan (labels, key goals, gripper) of a shipped file and seed, as recorded before surfaces
    (`python -m tamp.solve problems/X.yaml --seed S --sampler geometric --verify kinematic --json`), when the
    guarded place let go RECORDED_DROP above the support and opened fully: every step of a place is lower by what
    the drop lost since, its release and first rise open to refine.release_opening, and nothing else moved."""
    import json

    from tamp.domains.stack import refine
    from tamp.solver import solve

    RECORDED_DROP = 0.01

    expected = json.loads((Path(__file__).parent / "data" / "plans_before_surfaces.json").read_text())[name]
    problem, seed = name.rsplit("-", 1)
    problem_spec = load_problem(problem, int(seed))
    r = solve(problem_spec, "geometric", seed=int(seed))
    assert r.success
    got = [[s.label, *_goal_of(s.goal), float(s.gripper)] for s in r.plan.steps]
    assert [g[0] for g in got] == [e[0] for e in expected]
    for g, e, step in zip(got, expected, r.plan.steps):
        if e[0].startswith("place("):
            e[1][2] -= RECORDED_DROP - refine.GUARDED_DROP
        if e[0].endswith((":open_gripper", ":align_with_stack_again")):
            e[3] = 0.06  # a 5 cm cube is let go at 6 cm (1 cm of play), no longer the full 8.5 cm
        turn = (np.subtract(g[2], e[2]) + np.pi) % (2 * np.pi) - np.pi  # rpy near +-pi may read either sign
        assert np.allclose(g[1], e[1], atol=2e-6) and np.allclose(turn, 0.0, atol=2e-6) and math.isclose(g[3], e[3])


def _goal_of(X):
    from tamp.geometry import ee_pose_vector

    v = ee_pose_vector(np.asarray(X))
    return v[:3], v[3:6]


def test_near_the_edge_of_reach_a_pick_lifts_as_far_as_the_arm_can():
    """The top of a two-block stack 0.68 m out: the full 10 cm lift leaves the UR5's reach (checked here), so
    the pick lifts by one of the shorter rises (refine.PICK_LIFT_FALLBACKS) and the plan is found."""
    from tamp.domains.stack import refine

    data = world([{"name": "a", "size": 0.045, "on": "table_nx", "position": [-0.64, -0.236], "yaw": 4.32},
                  {"name": "b", "size": 0.045, "on": "a"}],
                 {"on": [["b", "table_py"]]})
    r = _solve(parse_stack(data, "<w>", 0))
    assert r.success, r.reason
    grasp, lift = [s for s in r.plan.steps if str(s.action) == "pick(b)"][1::2]
    rise = lift.goal[2, 3] - grasp.goal[2, 3]
    assert any(math.isclose(rise, f, abs_tol=1e-6) for f in refine.PICK_LIFT_FALLBACKS), rise
    from tamp.arm import ur5

    up = refine.raised(grasp.goal, refine.PICK_LIFT_UP)
    assert not ur5.tcp_inverse(up)


def test_near_the_edge_of_reach_a_pick_approaches_from_as_high_as_the_arm_can():
    """The top of a six-block stack 0.51 m out: the UR5 reaches its grasp but not the 5 cm approach above it
    (checked here), so the pick approaches from one of the lower heights (refine.PICK_ALIGN_FALLBACKS) and
    is refined."""
    from tamp.arm import ur5
    from tamp.domains.stack import refine

    names = ["a", "b", "c", "d", "e", "f"]
    blocks = [{"name": "a", "size": 0.045, "on": "table_nx", "position": [-0.44, -0.263], "yaw": 1.5}]
    blocks += [{"name": n, "size": 0.045, "on": below} for below, n in zip(names, names[1:])]
    r = _solve(parse_stack(world(blocks, {"on": [["f", "table_py"]]}), "<w>", 0))
    assert r.success, r.reason
    align, grasp = [s for s in r.plan.steps if str(s.action) == "pick(f)"][:2]
    up = align.goal[2, 3] - grasp.goal[2, 3]
    assert any(math.isclose(up, f, abs_tol=1e-6) for f in refine.PICK_ALIGN_FALLBACKS), up
    assert ur5.tcp_inverse(grasp.goal) and not ur5.tcp_inverse(refine.raised(grasp.goal, refine.PICK_ALIGN_UP))


def test_a_spot_for_a_goal_tower_keeps_its_top_in_reach():
    """A block that carries a goal tower of four is put where the UR5 reaches the tower's top from above; a
    lone block may go anywhere within plain reach."""
    from tamp.arm.ur5 import tcp_inverse
    from tamp.domains.stack import samplers

    names = ["a", "b", "c", "d"]
    data = world([{"name": n, "size": 0.045, "on": "table_px", "position": [0.5, -0.3 + 0.15 * i]}
                  for i, n in enumerate(names)], {"on": [["b", "a"], ["c", "b"], ["d", "c"]]})
    p = parse_stack(data, "<w>", 0)
    assert samplers.goal_height_above(p, "a") == pytest.approx(3 * 0.045)
    assert samplers.goal_height_above(p, "d") == 0.0
    from tamp.registry import get_domain

    p_state = get_domain("stack").make_world(p, render=False).initial_state()
    table = p.surface("table_px")
    top = table.top_z + 4 * 0.045 + samplers.SPOT_REACH_UP
    yaw, spots = samplers.surface_spots(p, p_state, "a", "table_px", 8, np.random.default_rng(0))
    assert spots
    for c in spots:
        assert any(tcp_inverse(samplers.top_down([c[0], c[1], top], yaw + m * math.pi / 2)) for m in range(2))
    _, lone = samplers.surface_spots(p, p_state, "d", "table_px", 8, np.random.default_rng(0))
    assert max(np.hypot(c[0], c[1]) for c in lone) > max(np.hypot(c[0], c[1]) for c in spots)
