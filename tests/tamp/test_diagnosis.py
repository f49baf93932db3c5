"""Tests of tamp.diagnosis: what a failed solve reports of its proposals and of its execution check."""
from tamp.diagnosis import Diagnosis


def test_the_stage_where_proposals_failed_is_counted_per_option():
    d = Diagnosis()
    d.record("pick(red)", False, "grasp_offset", "fingers missed red", stage="pick(red):grasp")
    d.record("pick(red)", False, "grasp_offset", "fingers missed red again", stage="pick(red):grasp")
    d.record("pick(red)", False, "ik", "no IK", stage="pick(red):lift")
    d.record("pick(red)", True)
    table = d.as_dict()["options"]["pick(red)"]
    assert table["stages"] == {"pick(red):grasp": 2, "pick(red):lift": 1}
    assert table["tried"] == 4 and table["refined"] == 1 and table["failures"] == {"grasp_offset": 2, "ik": 1}
    assert table["examples"]["grasp_offset"] == "fingers missed red"  # the first reason seen of a rule


def test_an_execution_failure_is_reported_after_the_proposals_and_kept_in_the_json():
    d = Diagnosis()
    d.record("place(red,on=blue)", True)
    d.execution = {"kind": "physics", "reason": "red toppled off blue"}
    lines = d.report()
    assert lines[-1] == "execution (physics): red toppled off blue"
    assert d.as_dict()["execution"] == {"kind": "physics", "reason": "red toppled off blue"}
    assert Diagnosis().as_dict()["execution"] is None and "execution" not in " ".join(Diagnosis().report())


def test_a_diagnosis_asked_for_motion_keeps_each_attempts_calls_and_the_plan_ends_where_its_attempts_did():
    """`Diagnosis(motion=[])`: every refinement attempt's (ok, end state, motion calls), all the motion the solve
    spent; the plan's options (`SolveResult.outcome`) end in the very end states of the attempts they came from."""
    from tamp.problem import load_problem
    from tamp.solver import solve

    d = Diagnosis(motion=[])
    r = solve(load_problem("tower3", seed=0), "geometric", seed=0, search="mcts", diagnosis=d)
    assert r.success and r.outcome is not None and r.outcome.plan is r.plan
    assert len(d.motion) == d.tried and sum(calls for _, _, calls in d.motion) == r.stats.motion_calls
    ends = [end for ok, end, _ in d.motion if ok]
    assert r.outcome.options and all(any(o.end_state is e for e in ends) for o in r.outcome.options)
    assert Diagnosis().motion is None  # kept only when asked for
