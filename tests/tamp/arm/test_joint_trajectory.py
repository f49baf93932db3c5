"""tamp.arm.joint_trajectory: a plan becomes one timed joint trajectory per arm motion (absolute times, the UR5's joint
names) with gripper commands; every point is checked against the UR5's joint limits, and a trajectory over a limit
is reported with the joint and the time."""
import numpy as np
import pytest

from tamp.arm import joint_trajectory as jt
from tamp.arm import ur5
from tamp.motion import Trajectory
from tamp.plan import Plan, PlanStep
from tamp.problem import load_problem
from tamp.solver import solve

UR5 = jt.JointLimits.of(ur5.DESCRIPTION)
UR5_NAMES = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
             "wrist_3_joint")


@pytest.fixture(scope="module")
def plan():
    result = solve(load_problem("stack_obstacle", seed=3), "geometric", seed=3)
    assert result.success, result.reason
    return result.plan


def test_a_plan_becomes_one_timed_trajectory_per_arm_motion_with_gripper_commands(plan):
    traj = jt.from_plan(plan, UR5.names)
    assert traj.joint_names == UR5_NAMES == UR5.names
    moving = [s for s in plan.steps if not s.label.endswith("_gripper")]
    assert [s.label for s in traj.segments] == [s.label for s in moving]
    # the place lets go narrow (refine.release_opening) and opens fully on its last rise
    assert [g.label for g in traj.gripper] == ["pick(green):align", "pick(green):close_gripper",
                                              "place(on=red):open_gripper", "place(on=red):done"]
    release = next(s.gripper for s in plan.steps if s.label == "place(on=red):open_gripper")
    assert [g.width for g in traj.gripper] == [0.085, plan.steps[2].gripper, release, 0.085] and release < 0.085
    starts = np.cumsum([0.0] + [s.trajectory.duration for s in plan.steps])
    by_label = {s.label: t for s, t in zip(plan.steps, starts)}
    for seg in traj.segments:  # absolute times: each motion starts when the steps before it have ended
        assert seg.t[0] == pytest.approx(by_label[seg.label]) and np.all(np.diff(seg.t) > 0)
    ends = [(s.t[0], s.t[-1]) for s in traj.segments]
    assert all(a_end <= b_start + 1e-12 for (_, a_end), (b_start, _) in zip(ends, ends[1:]))
    assert traj.duration == pytest.approx(plan.duration)


def test_a_planned_trajectory_is_within_the_ur5_limits_and_says_by_how_much(plan):
    check = jt.check_limits(jt.from_plan(plan, UR5.names), UR5)
    assert check.ok and [p.split(" ")[1] for p in check.peaks] == ["position", "velocity", "acceleration"]
    assert all(p.split(" ")[2].endswith("%") and "at joint " in p for p in check.peaks)
    assert int(check.peaks[1].split(" ")[2][:-1]) <= 100


def step(label, t, q, qd, gripper=0.085):
    t, q, qd = np.asarray(t, float), np.asarray(q, float), np.asarray(qd, float)
    return PlanStep(None, label, np.eye(4), gripper, q, Trajectory(t, q, qd))


def too_fast_plan() -> Plan:
    """Two steps: wrist_3 at 4 rad/s (over the UR5's 3.14) at t = 0.6 s, in the second step."""
    t = np.linspace(0.0, 1.0, 11)
    q = np.zeros((11, 6))
    q[:, 0] = 0.1 * t
    slow = step("a:align", t, q, np.gradient(q, t, axis=0))
    fast_qd = np.zeros((11, 6))
    fast_qd[1:-1, 0] = 0.1
    fast_qd[1:-1, 5] = 2.0
    fast_qd[5, 5] = 4.0  # t = 1.0 + 0.5 s absolute
    fast_q = q[-1] + np.cumsum(fast_qd * 0.1, axis=0)
    return Plan((), (slow, step("a:grasp", t, fast_q, fast_qd)))


def test_a_trajectory_over_a_velocity_limit_is_reported_with_the_joint_and_the_time():
    check = jt.check_limits(jt.from_plan(too_fast_plan(), UR5.names), UR5)
    velocity = [v for v in check.violations if v.startswith("velocity")]
    assert not check.ok and len(velocity) == 1
    assert velocity[0].startswith("velocity of wrist_3_joint 4.000 rad/s at t=1.500 s (a:grasp) is over the UR5's "
                                  "limit 3.142 rad/s (127% of it)")
    assert not any("shoulder_pan" in v for v in check.violations)


def _accelerating(a: float) -> Plan:
    """One step whose shoulder_lift speeds up at `a` rad/s^2 for 0.5 s, then slows at the same rate."""
    t = np.linspace(0.0, 1.0, 101)
    qd = np.zeros((101, 6))
    qd[:, 1] = np.where(t <= 0.5, a * t, a * (1.0 - t))
    q = np.zeros((101, 6))
    q[1:, 1] = np.cumsum(0.5 * (qd[1:, 1] + qd[:-1, 1]) * np.diff(t))
    return Plan((), (step("c:align", t, q, qd),))


def test_an_acceleration_over_the_limit_is_reported_and_one_below_it_is_not():
    """The UR5's 3 rad/s^2: 3.3 is a violation naming the joint; 2.9 passes (with the limit 1000x higher both
    would pass; with it at 0 both would fail)."""
    over = jt.check_limits(jt.from_plan(_accelerating(3.3), UR5.names), UR5)
    accel = [v for v in over.violations if v.startswith("acceleration")]
    assert len(accel) == 1 and accel[0].startswith("acceleration of shoulder_lift_joint 3.300 rad/s^2")
    assert "(110% of it)" in accel[0]
    under = jt.check_limits(jt.from_plan(_accelerating(2.9), UR5.names), UR5)
    assert under.ok, under.violations
    assert any(p.startswith("peak acceleration 97% of the limit at joint shoulder_lift_joint") for p in under.peaks)


def test_a_value_just_over_its_limit_never_reads_100_percent():
    assert jt._percent(1.0013) == "100.1%" and jt._percent(1.00004) == "100.004%"
    assert jt._percent(1.27) == "127%" and jt._percent(1.0) == "100%" and jt._percent(0.5) == "50%"


def test_a_position_over_the_elbow_s_limit_is_reported():
    t = np.linspace(0.0, 1.0, 5)
    q = np.zeros((5, 6))
    q[:, 2] = np.linspace(3.0, 3.3, 5)  # the elbow past +pi
    check = jt.check_limits(jt.from_plan(Plan((), (step("b:lift", t, q, np.full((5, 6), 0.0)),)), UR5.names), UR5)
    assert [v.split(" at ")[0] for v in check.violations] == ["position of elbow_joint 3.150 rad"]
