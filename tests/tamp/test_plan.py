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
