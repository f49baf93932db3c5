"""A navigation option with execution error (tamp/domains/navigate/run_option.py) in the closed loop: an
end pose pushed out of the standoff tolerances is seen and the drive re-planned; open-loop misses."""
from tamp.closed_loop import run_episode
from tamp.plan import ExecutionNoise
from tamp.problem import load_problem
from tamp.solver import make_sampler

PUSHED = ExecutionNoise(faults=((0, 0.4, 0.4, 0.0),))  # 57 cm off the planned standoff pose


def test_a_drive_ending_off_its_standoff_is_re_planned_closed_loop_and_missed_open_loop():
    problem = load_problem("navigate", seed=0)
    closed = run_episode(problem, make_sampler("geometric", 0, "navigate"), "geometric", 0, noise=PUSHED)
    assert closed.executed[0].verdict == "failed" and "at: None" in closed.executed[0].why
    assert len(closed.replans) == 1 and closed.success, closed.reason
    opened = run_episode(problem, make_sampler("geometric", 0, "navigate"), "geometric", 0, mode="open-loop",
                         noise=PUSHED)
    assert not opened.success and "goal does not hold" in opened.reason
