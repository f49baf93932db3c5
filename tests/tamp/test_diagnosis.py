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
