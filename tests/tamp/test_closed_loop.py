"""Closed-loop execution (tamp/closed_loop.py): a release knocked off its target is seen and re-planned
until the goal holds; the same fault executed blind fails; a failure with no re-plan left exits 1 with
its reason, and the JSON and the HTML recording show the executed options and the re-plans."""
import html
import json

import pytest

from tamp import viz
from tamp.cli import EXIT_FAILED, UserError
from tamp.closed_loop import episode_json, run_episode
from tamp.registry import domain_of
from tamp.plan import ExecutionNoise
from tamp.problem import load_problem
from tamp.solve import main
from tamp.solver import make_sampler

# the default scene (seed 0) plans pick(yellow), place(yellow, on=green); 3 cm added to the expert's
# noise at the release puts yellow's centre 4.6 cm off green's: it topples off
KNOCKED_RELEASE = ExecutionNoise(0.018, 0.18, faults=((1, 0.03, 0.0, 0.0),))


@pytest.fixture(scope="module")
def problem():
    return load_problem("stack_obstacle", seed=0)


@pytest.fixture(scope="module")
def recovered(problem):
    world = domain_of(problem).make_world(problem)
    ep = run_episode(problem, make_sampler("geometric", 0), "geometric", 0, mode="closed-loop",
                     noise=KNOCKED_RELEASE, max_replans=3, world=world)
    return world, ep


def test_a_release_knocked_off_its_target_is_re_planned_until_the_goal_holds(problem, recovered):
    world, ep = recovered
    domain = domain_of(problem)
    assert ep.first_plan == ("pick(yellow)", "place(yellow,on=green)")
    place = ep.executed[1]
    assert place.option == "place(yellow,on=green)" and place.verdict == "failed"
    assert "symbolic state is not the planned one" in place.why, place.why
    assert any(r.after_option == 1 and r.solved for r in ep.replans)
    assert len(ep.executed) > 2  # the re-plan's options ran
    assert ep.success, ep.reason
    final = ep.frames[-1][1]
    assert domain.goal_reached(domain.symbolic_state(world, final), problem.goal)


def test_the_episode_json_records_every_option_and_re_plan(recovered):
    _, ep = recovered
    data = json.loads(json.dumps(episode_json(ep)))
    assert [e["option"] for e in data["executed"]] == [e.option for e in ep.executed]
    assert len(data["replans"]) == len(ep.replans) >= 1
    assert all(r["why"] and r["options"] for r in data["replans"])
    assert data["noise"]["faults"] == [[1, 0.03, 0.0, 0.0]]


def test_the_html_recording_marks_each_re_plan(recovered, tmp_path):
    world, ep = recovered
    marks = [viz.Marker(r.t_s, f"re-plan {i + 1}: {r.why}") for i, r in enumerate(ep.replans)]
    page = viz.write_html(world, ep.frames, tmp_path / "run.html", markers=marks).read_text()
    assert "tamp-caption" in page
    assert all(html.escape(m.text) in page for m in marks)
    assert any("place(yellow,on=green) failed" in m.text for m in marks)
    meshcat = viz.make_meshcat()
    viz.animate(meshcat, world, ep.frames, markers=marks)
    assert all(meshcat.HasPath(f"{viz.ROOT}/markers/marker_{i}") for i in range(len(marks)))


def test_open_loop_executes_the_same_fault_blind_and_fails(problem):
    ep = run_episode(problem, make_sampler("geometric", 0), "geometric", 0, mode="open-loop",
                     noise=ExecutionNoise(faults=((1, 0.03, 0.0, 0.0),)))
    assert not ep.success and not ep.replans
    assert "goal does not hold" in ep.reason and "place(yellow,on=green) failed" in ep.reason, ep.reason


def test_a_failure_with_no_re_plan_left_exits_1_with_its_reason(tmp_path, capsys):
    # world 100002 at twice the expert's noise: the first grasp closes beside the block
    out = tmp_path / "run.json"
    rc = main(["stack_obstacle", "--seed", "100002", "--sampler", "geometric", "--execute", "closed-loop",
               "--noise", "0.036,0.36", "--max-replans", "0", "--json", str(out)])
    assert rc == EXIT_FAILED
    text = capsys.readouterr().out
    data = json.loads(out.read_text())
    assert not data["success"] and data["replans"] == []
    assert data["executed"][0]["verdict"] == "failed"
    assert "gripper closed beside" in data["reason"] and "not recovered after 0 re-plan(s)" in data["reason"]
    assert "FAILED: " + data["reason"] in text


@pytest.mark.parametrize("noise", ["0.02", "a,b", "-0.01,0.1"])
def test_bad_noise_is_a_user_error(noise):
    with pytest.raises(UserError, match="--noise"):
        main(["stack_obstacle", "--sampler", "geometric", "--execute", "closed-loop", f"--noise={noise}"])
