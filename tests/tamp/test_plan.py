"""Tests of tamp.plan: the plan and result value objects."""


def test_an_execution_result_prints_short_whatever_its_timeline():
    """print() of an 8-option plan's result wrote 1,085,668 bytes (every frame's WorldState): now one line."""
    import numpy as np

    from tamp.plan import ExecutionResult
    from tamp.state import WorldState

    state = WorldState(q=np.zeros(6), object_poses={"red": np.eye(4)})
    result = ExecutionResult(True, "", state, frames=[(0.01 * i, state) for i in range(5000)], duration_s=50.0,
                             steps_done=40)
    text = repr(result)
    assert len(text) < 300 and "\n" not in text and "<5000 frames>" in text and "steps_done=40" in text


def test_search_stats_count_every_searchs_iterations_under_the_json_key_users_read():
    """`SearchStats.iterations` counts MCTS descents, greedy's and the PDDL search's refined proposals; the plan
    JSON keeps calling it "mcts_iterations"."""
    from tamp.plan import SearchStats

    doc = SearchStats(iterations=3).as_dict()
    assert doc["mcts_iterations"] == 3 and "iterations" not in doc
    assert list(doc)[:2] == ["plan_time_s", "mcts_iterations"]


def test_a_solve_result_says_what_its_search_and_diagnosis_are():
    import dataclasses

    from tamp.plan import SolveResult

    types = {f.name: f.type for f in dataclasses.fields(SolveResult)}
    assert types["search"] == "Search | None" and types["diagnosis"] == "Diagnosis | None"
    assert types["outcome"] == "SearchOutcome | None"

