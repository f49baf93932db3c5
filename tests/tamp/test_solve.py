"""End to end: python -m tamp.solve, its JSON contract, exit codes, determinism, infeasible problems."""
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from tamp import make_world
from tamp.problem import load_problem
from tamp.search import SearchConfig
from tamp.solver import sampler_for_problem, solve
from tests.tamp.scenes import BOXED

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = str(ROOT / "problems" / "stack_obstacle.yaml")


def run_cli(*args, timeout=240):
    return subprocess.run([sys.executable, "-m", "tamp.solve", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def check_contract(doc: dict, n_joints: int = 6) -> None:
    """The plan JSON the README documents, field by field (trajectory rows of the robot's `n_joints`: the UR5's six,
    a navigation base's three)."""
    assert set(doc) >= {"problem", "seed", "sampler", "solved", "success", "plan", "stats"}
    assert isinstance(doc["solved"], bool) and isinstance(doc["success"], bool)
    for key in ("plan_time_s", "mcts_iterations", "sampler_calls", "ik_calls", "motion_calls", "motion_time_s"):
        assert isinstance(doc["stats"][key], (int, float)) and doc["stats"][key] >= 0
    for step in doc["plan"]:
        assert set(step) >= {"action", "goal", "gripper", "trajectory"}
        assert len(step["goal"]["xyz"]) == 3 and len(step["goal"]["rpy"]) == 3
        t, q = step["trajectory"]["t"], step["trajectory"]["q"]
        assert len(t) == len(q) >= 2 and all(len(row) == n_joints for row in q)
        assert t[0] == 0.0 and all(b >= a for a, b in zip(t, t[1:]))


def test_seeded_solve_of_the_default_problem_succeeds_and_its_json_follows_the_contract(tmp_path):
    out = tmp_path / "plan.json"
    r = run_cli(DEFAULT, "--sampler", "geometric", "--seed", "1", "--json", out)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "SUCCESS" in r.stdout
    doc = json.loads(out.read_text())
    check_contract(doc)
    assert doc["success"] and doc["solved"] and doc["sampler"] == "geometric"
    labels = [s["action"] for s in doc["plan"]]
    assert labels[0].endswith(":align") and labels[-1].endswith(":done") and len(labels) == 9
    # verified in physics by default: the record names the kind, the verdict and where the blocks ended
    v = doc["verification"]
    assert v["kind"] == "physics" and v["verdict"] == "verified" and v["reason"] == ""
    assert set(v["final_block_poses"]) == {"red", "blue", "yellow", "green"}
    motion = sum(s["trajectory"]["t"][-1] for s in doc["plan"])
    assert motion <= v["sim_time_s"] <= motion + 1.0 + 1e-3  # the plan, then at most 1 s settling
    assert "in physics" in r.stdout
    # consecutive steps join up: each trajectory starts where the previous one ended
    for a, b in zip(doc["plan"], doc["plan"][1:]):
        assert np.allclose(a["trajectory"]["q"][-1], b["trajectory"]["q"][0], atol=1e-6)


def test_same_seed_gives_the_same_plan(tmp_path):
    docs = []
    for i in range(2):
        out = tmp_path / f"p{i}.json"
        assert run_cli(DEFAULT, "--sampler", "geometric", "--seed", "4", "--json", out).returncode == 0
        doc = json.loads(out.read_text())
        docs.append([(s["action"], s["goal"], s["trajectory"]["q"]) for s in doc["plan"]])
    assert docs[0] == docs[1]




def test_boxed_in_target_ends_with_exit_1_and_a_reason(tmp_path):
    path = tmp_path / "boxed.yaml"
    path.write_text(textwrap.dedent(BOXED))
    out = tmp_path / "boxed.json"
    r = run_cli(path, "--sampler", "geometric", "--iterations", "100", "--time-limit", "120", "--json", out)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "FAILED: no plan within 100 iterations" in r.stdout and "infeasible" in r.stdout
    doc = json.loads(out.read_text())
    check_contract(doc)
    assert not doc["solved"] and not doc["success"] and doc["plan"] == [] and doc["reason"]


@pytest.mark.parametrize("args, needle", [
    (["missing.yaml"], "no such file"),
    ([DEFAULT, "--time-limit", "-1"], "--time-limit"),
    ([DEFAULT, "--time-limit", "nan"], "--time-limit: expected a positive, finite number of seconds, got nan"),
    ([DEFAULT, "--time-limit", "inf"], "--time-limit: expected a positive, finite number of seconds, got inf"),
    ([DEFAULT, "--sampler", "bogus"], "invalid choice"),
    ([DEFAULT, "--sampler", "geometric", "--imagine", "x.png"], "--imagine"),
])
def test_bad_input_is_one_line_and_exit_2(args, needle):
    r = run_cli(*args)
    assert r.returncode == 2
    assert needle in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("flag", ["--json", "--html", "--imagine"])
def test_an_unwritable_output_is_refused_before_planning(tmp_path, flag):
    a_file = tmp_path / "not_a_folder"
    a_file.write_text("kept\n")
    for target, reason in ((a_file / "out.x", f"{a_file} is not a directory"), (tmp_path, "is a directory")):
        r = run_cli(DEFAULT, "--sampler", "learned", flag, target)
        assert r.returncode == 2, r.stdout + r.stderr
        assert r.stderr.strip() == f"error: {flag} {target}: cannot write the file: {reason}"
        assert "plan time" not in r.stdout  # refused before the search
    assert a_file.read_text() == "kept\n"


def test_a_goal_block_the_named_grid_weights_do_not_know_is_exit_2_before_planning(tmp_path):
    """Weights the user names are not swapped for others: the grid model refuses purple (the default
    learned sampler would plan it with the colour-agnostic model instead, with a note)."""
    path = tmp_path / "purple.yaml"
    path.write_text(textwrap.dedent("""
        robot: {start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]}
        blocks:
          - {name: red, position: [-0.46, 0.15]}
          - {name: purple, position: [-0.46, -0.15]}
        goal: {on: [purple, red]}
        """))
    r = run_cli(path, "--time-limit", "5", "--weights", "stack")  # the grid model, named
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stdout + r.stderr
    assert len(r.stderr.splitlines()) == 1 and r.stderr.startswith(f"error: {path}: the learned sampler's weights")
    assert "not trained on object 'purple'" in r.stderr and "plan time" not in r.stdout


def test_malformed_yaml_is_exit_2_and_names_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("blocks: [1, 2\n")
    r = run_cli(bad)
    assert r.returncode == 2 and str(bad) in r.stderr and "Traceback" not in r.stderr
    assert len([l for l in r.stderr.splitlines() if l.startswith("error")]) == 1


def test_solve_api_uses_a_sampler_object_and_reports_stats():
    from tamp.domains.stack.samplers import GeometricGoalSampler

    problem = load_problem(DEFAULT, seed=2)
    result = solve(problem, GeometricGoalSampler(seed=2), seed=2, plan_time_limit_s=30)
    assert result.success, result.reason
    assert result.stats.motion_calls > 0 and result.stats.iterations >= 1
    assert result.plan.options[0].kind == "pick" and result.plan.options[-1].kind == "place"
    assert result.frames[0][0] == 0.0 and result.frames[-1][1].held is None


def test_cli_html_recording_opens_in_chromium_and_draws_the_stack(tmp_path):
    from matplotlib.image import imread

    from tests.tamp import chromium
    from tests.tamp.test_viz import color_mask

    chromium.require("cannot screenshot the recording")
    html, png = tmp_path / "plan.html", tmp_path / "plan.png"
    r = run_cli(DEFAULT, "--sampler", "geometric", "--seed", "3", "--html", html)
    assert r.returncode == 0, r.stdout + r.stderr
    chromium.screenshot(html, png, budget_ms=12000)
    img = imread(png)[..., :3]
    table = color_mask(img, (0.76, 0.65, 0.50)).mean()
    assert table > 0.10  # the table fills a good part of the view
    blocks = sum(int(color_mask(img, c).sum()) for c in ((0.85, 0.12, 0.12), (0.15, 0.3, 0.85),
                                                          (0.95, 0.85, 0.1), (0.15, 0.7, 0.2)))
    assert blocks > 300


def test_tamp_never_imports_torch():
    code = "import sys, tamp, tamp.solve, tamp.datagen, tamp.viz; print('torch' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "False", r.stderr


# What `import tamp.solve` (the command before it reads its arguments) must not load: each comes with the code path
# that uses it (the learned sampler's training, the imagined-goal grid, --search pddl and the ConfigSpace and
# scipy.stats that unified-planning imports, --trajectory-out's export, the world's Drake and the planner's OMPL).
NOT_AT_IMPORT = ("torch", "matplotlib", "unified_planning", "ConfigSpace", "scipy", "tamp.arm.joint_trajectory",
                 "tamp.trajectory_files", "pydrake", "ompl", "importlib.metadata")


def test_importing_the_command_loads_no_package_of_a_path_it_has_not_taken():
    code = f"import sys, tamp.solve; print(sorted(m for m in {NOT_AT_IMPORT!r} if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr


def test_the_wall_clock_cap_only_stops_a_search_and_says_so():
    problem = load_problem(ROOT / "problems/stack_obstacle.yaml", seed=0)
    r = solve(problem, "geometric", seed=0, plan_time_limit_s=1e-9)
    assert not r.solved and r.plan is None
    assert r.reason.startswith(f"stopped by the wall-clock cap (1e-09 s) after 0 of {SearchConfig.max_iterations} iterations")
    assert "depends on this machine" in r.reason and "--iterations" in r.reason
    counted = solve(problem, "geometric", seed=0, max_iterations=1)  # the counted budget decides: 5 are needed
    assert not counted.solved and counted.stats.iterations == 1
    assert counted.reason == "no plan within 1 iterations (0 of 1 proposals infeasible)"
    assert solve(problem, "geometric", seed=0, max_iterations=5).solved


def test_samplers_see_only_what_a_robot_has_and_baselines_get_the_truth_by_name():
    """The Observation carries no scene; the search hands `truth=` only to samplers declaring needs_truth."""
    from tamp.protocol import GoalProposal
    from tamp.state import Observation

    assert {f for f in Observation.__dataclass_fields__} == {"image", "ee_pose", "gripper", "q", "prev_label"}
    seen = []

    class Spy:
        needs_image = False

        def __init__(self, needs_truth):
            self.needs_truth = needs_truth

        def propose(self, obs, action, k, **kw):
            seen.append((self.needs_truth, sorted(kw)))
            return [GoalProposal(np.eye(4), 0.0, 1.0)]

        def prior(self, obs):
            return {}

        def value(self, obs):
            return 0.5

    problem = load_problem(ROOT / "problems/stack_obstacle.yaml", seed=0)
    for needs in (False, True):
        solve(problem, Spy(needs), seed=0, max_iterations=2)
    assert (False, []) in seen and (True, ["truth"]) in seen
    assert all(kw == (["truth"] if needs else []) for needs, kw in seen)


def test_verify_kinematic_skips_physics_and_navigation_verifies_in_physics_by_default(tmp_path):
    out = tmp_path / "k.json"
    r = run_cli(DEFAULT, "--sampler", "geometric", "--seed", "1", "--verify", "kinematic", "--json", out)
    assert r.returncode == 0, r.stdout + r.stderr
    v = json.loads(out.read_text())["verification"]
    assert v["kind"] == "kinematic" and v["verdict"] == "verified" and v["sim_time_s"] is None
    nav = tmp_path / "n.json"
    r = run_cli(ROOT / "problems" / "navigate.yaml", "--sampler", "geometric", "--json", nav)
    assert r.returncode == 0, r.stdout + r.stderr
    v = json.loads(nav.read_text())["verification"]
    assert v["kind"] == "physics" and v["verdict"] == "verified" and v["sim_time_s"] > 0 and "note" not in v
    assert "in physics" in r.stdout and "note:" not in r.stdout


def test_the_physics_verdict_decides_and_its_reason_is_the_result_s():
    """solve(verify="physics"): the simulator's verdict decides, and its reason is the result's."""
    from dataclasses import replace

    from tamp.registry import get_domain
    problem = load_problem(DEFAULT, seed=0)
    r = solve(problem, "geometric", seed=0, verify="physics")
    assert r.success and r.verification["kind"] == "physics"
    # the same plan replayed with its support moved 3 cm: kinematic rules and physics both reject it
    from tamp.solver import verify_plan
    place = next(s.action for s in r.plan.steps if s.action.kind == "place")
    moved = replace(problem, blocks=tuple(replace(b, position=(b.position[0] + 0.03, *b.position[1:]))
                                          if b.name == place.target else b for b in problem.blocks))
    world = get_domain("stack").make_world(moved, render=False)
    ok, reason, frames, record = verify_plan(moved, world, world.initial_state(), r.plan, "physics")
    assert not ok and reason.startswith("in physics:") and "toppled" in reason, reason
    assert record["verdict"] == "failed" and record["kinematic"]["verdict"] == "failed"
    assert len(frames) > 10  # the simulated run, for the recording


def _stack_domain_with(monkeypatch, **verifiers):
    """The stacking domain with some of its verifiers (execute, simulate) replaced, for solve to find."""
    from dataclasses import replace

    from tamp import registry as domains

    monkeypatch.setitem(domains._loaded, "stack", replace(domains.get_domain("stack"), **verifiers))


def test_physics_failing_a_plan_the_kinematic_rules_pass_fails_the_solve_with_the_physics_reason(monkeypatch):
    from dataclasses import replace

    from tamp.registry import get_domain
    real = get_domain("stack").simulate
    said = "yellow (held) touched the table (9 N) at t=1.00 s during place(on=green):align_with_stack"
    _stack_domain_with(monkeypatch, simulate=lambda problem, plan, state: replace(real(problem, plan, state),
                                                                                  success=False, reason=said))
    problem = load_problem(DEFAULT, seed=0)
    r = solve(problem, "geometric", seed=0, verify="physics")
    assert r.plan is not None and not r.success and r.reason == f"in physics: {said}"
    v = r.verification
    assert v["kind"] == "physics" and v["verdict"] == "failed" and v["reason"] == said
    assert v["kinematic"] == {"verdict": "verified", "reason": ""} and "note" not in v
    assert solve(problem, "geometric", seed=0, verify="kinematic").success  # the rules alone pass it


def test_physics_passing_a_plan_the_kinematic_rules_reject_succeeds_with_a_note(monkeypatch):
    from dataclasses import replace

    from tamp.registry import get_domain
    real = get_domain("stack").execute
    said = "yellow released 1.2 cm inside its support's edge"
    _stack_domain_with(monkeypatch, execute=lambda world, state, plan: replace(real(world, state, plan),
                                                                               success=False, reason=said))
    problem = load_problem(DEFAULT, seed=0)
    r = solve(problem, "geometric", seed=0, verify="physics")
    assert r.success and r.reason == ""
    v = r.verification
    assert v["kind"] == "physics" and v["verdict"] == "verified" and v["kinematic"] == {"verdict": "failed",
                                                                                         "reason": said}
    assert v["note"] == f"the kinematic rules rejected this plan ({said}); physics accepts it"
    k = solve(problem, "geometric", seed=0, verify="kinematic")  # without physics the rules decide
    assert not k.success and k.reason == said and k.verification["kind"] == "kinematic"


def test_weights_are_for_the_learned_sampler_only(tmp_path):
    for args, words in ((["--sampler", "geometric", "--weights", "x.pt"], "only the learned sampler"),
                        (["--weights", str(tmp_path / "none.pt")], "weights file not found")):
        r = subprocess.run([sys.executable, "-m", "tamp.solve", "problems/stack_obstacle.yaml", *args], cwd=ROOT,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_a_failed_solve_names_the_option_that_never_refined_and_why(tmp_path):
    """The boxed-in target: every place on blue collides, so place(red,on=blue) is the bottleneck and
    goal_collision its top rule, in the printed diagnosis and in the JSON table (a counted budget)."""
    path = tmp_path / "boxed.yaml"
    path.write_text(textwrap.dedent(BOXED))
    out = tmp_path / "boxed.json"
    r = run_cli(path, "--sampler", "geometric", "--iterations", "120", "--time-limit", "120", "-q", "--json", out)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "options that never refined" in r.stdout
    line = next(ln for ln in r.stdout.splitlines() if ln.strip().startswith("place(red,on=blue):"))
    assert "goal_collision" in line and "/ 0" in line
    table = json.loads(out.read_text())["diagnosis"]
    assert table["bottleneck"] == "place(red,on=blue)"
    place = table["options"]["place(red,on=blue)"]
    assert place["refined"] == 0 and place["tried"] > 0
    assert next(iter(place["failures"])) == "goal_collision"
    assert "goal in collision" in place["examples"]["goal_collision"]
    # it names what collides: the gripper (or the held red block) with blue's walls, summed over the IK solutions
    example = place["examples"]["goal_collision"]
    assert " with wall_" in example and " of 8)" in example, example
    assert table["options"]["pick(red)"]["refined"] > 0  # the pick itself is fine
    assert table["proposals_tried"] == sum(o["tried"] for o in table["options"].values())
    # which orderings it got through and which goal facts stayed false
    assert table["search"] == {"deepest": ["pick(red)"], "never_reached": ["on(red, blue)"]}
    assert "the deepest ordering the search refined (1 option): pick(red)" in r.stdout
    assert "goal facts that held in no state the search reached: on(red, blue)" in r.stdout
    assert "search:" not in r.stderr  # -q: no progress lines


def test_the_default_learned_model_reads_a_colour_no_shipped_model_was_trained_on(tmp_path):
    """The default weights are the colour-agnostic stack_hue: a cyan block plans, without a note, a fallback or
    a traceback; the fixed-colour grid model (--weights stack) refuses it in one line naming stack_hue."""
    path = tmp_path / "cyan.yaml"
    path.write_text(textwrap.dedent("""
        name: cyan_on_blue
        robot: {start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]}
        blocks:
          - {name: cyan, color: cyan, position: [-0.46, 0.15]}
          - {name: blue, position: [-0.46, -0.15]}
        goal: {on: [cyan, blue]}
    """))
    problem = load_problem(path)
    sampler = sampler_for_problem("learned", problem)
    assert Path(sampler.source).parent.name == "stack_hue" and sampler.untrained_objects(problem) == ()
    r = run_cli(path, "--iterations", "30", "-q", "--verify", "kinematic")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and "note:" not in r.stderr
    grid = run_cli(path, "--weights", "stack", "--iterations", "5", "-q", "--verify", "kinematic")
    assert grid.returncode == 2 and "Traceback" not in grid.stderr, grid.stderr
    assert "not trained on object 'cyan'" in grid.stderr and "stack_hue" in grid.stderr


TABLE_GOAL = """
    name: green_off_blue
    robot: {start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]}
    blocks:
      - {name: red, position: [-0.46, 0.15]}
      - {name: blue, position: [-0.46, -0.15]}
      - {name: green, on: blue}
    goal: {on: [[green, table], [red, blue]]}
"""
AT_POSE_GOAL = """
    name: red_to_a_pose
    robot: {start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]}
    blocks:
      - {name: red, position: [-0.46, 0.15]}
      - {name: blue, position: [-0.46, -0.15]}
    goal: {at_pose: [{object: red, position: [-0.40, 0.0, 0.025]}]}
"""


@pytest.mark.parametrize("scene", [TABLE_GOAL, AT_POSE_GOAL], ids=["on_table", "at_pose"])
def test_the_default_sampler_plans_a_goal_on_the_table(tmp_path, scene):
    """A place on a surface is an option no shipped model was trained on (it crashed with KeyError 'table'):
    its goals come from the true-pose sampler, one note says so, and the network plans the rest."""
    path = tmp_path / "scene.yaml"
    path.write_text(textwrap.dedent(scene))
    out = tmp_path / "plan.json"
    r = run_cli(path, "--iterations", "60", "-q", "--verify", "kinematic", "--json", out)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    assert "were not trained on placing on table" in r.stderr
    labels = [step["action"] for step in json.loads(out.read_text())["plan"]]
    assert any(label.startswith("place(on=table)") for label in labels)
    assert any(label.startswith("pick(") for label in labels)


def test_the_learned_sampler_proposes_nothing_for_an_option_it_was_never_trained_on():
    """Plugged into another planner, the sampler answers [] (and can_propose False) for a place on a surface,
    instead of raising, and the same proposals as before for the options it knows."""
    from tamp.domains.stack.options import Action

    problem = load_problem("explicit_scene")
    sampler = sampler_for_problem("learned", problem)
    world = make_world(problem)
    obs = world.observe(world.initial_state())
    table, blue = Action("place", "red", "table"), Action("place", "red", "blue")
    assert not sampler.can_propose(table) and sampler.can_propose(blue)
    assert sampler.propose(obs, table, k=4) == []
    both = sampler.propose_many(obs, [table, blue], k=4)
    assert both[table] == [] and len(both[blue]) == 4


def _spin(seconds: float) -> None:
    import time

    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pass


def test_a_hard_scene_runs_to_the_end_of_its_counted_budget_alone_and_beside_busy_loops(tmp_path):
    """The boxed-in scene never plans: the iteration budget, not the clock, ends both runs, so the JSON
    (plan, counts, the diagnosis table) is the same beside two busy processes."""
    import multiprocessing

    from tamp.search import SearchConfig
    from tamp.solver import result_json

    path = tmp_path / "boxed.yaml"
    path.write_text(textwrap.dedent(BOXED))
    problem = load_problem(path, seed=0)
    cfg = SearchConfig(max_iterations=80)

    def untimed() -> dict:
        doc = result_json(solve(problem, "geometric", seed=0, config=cfg))
        return {**doc, "stats": {k: v for k, v in doc["stats"].items() if not k.endswith("time_s")}}

    idle = untimed()
    hogs = [multiprocessing.get_context("spawn").Process(target=_spin, args=(120.0,), daemon=True) for _ in range(2)]
    for h in hogs:
        h.start()
    try:
        busy = untimed()
    finally:
        for h in hogs:
            h.terminate()
            h.join()
    assert idle["reason"].startswith("no plan within 80 iterations")
    assert idle["stats"]["mcts_iterations"] == 80 and busy == idle


def test_a_failed_learned_solve_names_how_the_scene_differs_from_its_training_worlds(tmp_path):
    """A scene of 3 blocks (the grid model saw 4), one turned 45 degrees, one of a colour it never saw."""
    scene = (ROOT / "problems/explicit_scene.yaml").read_text()
    path = tmp_path / "turned.yaml"
    path.write_text(scene.replace("    yaw: 0.2", "    yaw: 0.785").replace("    color: red", "    color: cyan"))
    out = tmp_path / "turned.json"
    r = run_cli(path, "--weights", str(ROOT / "learned/weights/model.pt"), "--iterations", "20", "-q",
                "--verify", "kinematic", "--json", out)
    assert r.returncode == 1, r.stdout + r.stderr
    note = next(ln for ln in r.stdout.splitlines() if ln.startswith("note:"))
    assert "3 blocks (trained on 4)" in note and "turned 45 deg" in note and "never in its training worlds: red" in note
    assert "try instead: --sampler geometric" in r.stdout
    assert json.loads(out.read_text())["diagnosis"]["advice"][0] == note


def test_the_default_search_is_chosen_by_the_problem_and_said():
    """--search auto (the default): a blocks world of four tables and a start stack gets PDDL skeletons (MCTS
    spent its 250 iterations and 889 motion calls on drake-tamp's three-table tower and failed); a one-table
    scene stays with MCTS, with no note."""
    from tamp.solver import choose_search, summary

    blocks = load_problem("blocksworld_example")
    assert choose_search("auto", blocks) == ("pddl", "--search auto chose pddl: 4 surfaces, blocks that start stacked")
    assert choose_search("mcts", blocks) == ("mcts", "")
    assert choose_search("auto", load_problem("stack_obstacle")) == ("mcts", "")
    result = solve(blocks, "geometric", seed=0)
    assert result.success and result.search_name == "pddl"
    text = summary(result)
    assert "note: --search auto chose pddl" in text and "iterations of pddl" in text and "MCTS" not in text


def test_named_weights_plan_a_goal_on_the_table_as_the_default_does(tmp_path):
    """--weights built its sampler apart from solve() and skipped the rule for untrained options: the table's
    places got no proposals. One constructor serves both."""
    path = tmp_path / "scene.yaml"
    path.write_text(textwrap.dedent(TABLE_GOAL))
    r = run_cli(path, "--weights", "stack_hue", "--iterations", "60", "-q", "--verify", "kinematic", "--search", "mcts")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "were not trained on placing on table" in r.stderr and "Traceback" not in r.stderr


def test_the_summary_of_a_goal_that_holds_at_the_start_prints_an_empty_plan():
    """A goal already reached gives a plan of no steps: its table has a header and no rows (it raised TypeError)."""
    from tamp.plan import Plan, SearchStats, SolveResult
    from tamp.solver import summary

    result = SolveResult("p", 0, "geometric", True, True, Plan((), ()), SearchStats(), "",
                         verification={"kind": "kinematic"})
    lines = summary(result).splitlines()
    assert lines[1].split() == ["#", "sub-action", "goal", "xyz", "(m)", "grip", "time", "s"]
    assert lines[-1].startswith("SUCCESS")


def test_the_library_and_the_command_lines_each_verify_by_one_named_default():
    """solve() and verify_plan() check kinematically by default (DEFAULT_VERIFY); tamp.solve and tamp.verify run
    the simulator (CLI_VERIFY)."""
    import importlib
    import inspect

    from tamp.solver import CLI_VERIFY, DEFAULT_VERIFY, solve, verify_plan

    solve_cli, verify_cli = importlib.import_module("tamp.solve"), importlib.import_module("tamp.verify")

    assert DEFAULT_VERIFY == "kinematic" and CLI_VERIFY == "physics"
    for fn in (solve, verify_plan):
        assert inspect.signature(fn).parameters["verify"].default == DEFAULT_VERIFY
    assert solve_cli.parse_args(["stack_obstacle"]).verify == CLI_VERIFY
    assert verify_cli.parse_args(["scene.yaml", "plan.json"]).verify == CLI_VERIFY
