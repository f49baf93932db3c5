"""One stacking option executed in Drake's simulator with execution error, for the closed loop.

The error is the expert's model (expert.py): the TCP ends each descent (pick's grasp, place's
add_to_stack) off by (dx, dy) and turned by dyaw about world z, the error building up along the descent;
the steps after it (close / open the gripper, lift, back up) start from where the descent really ended.
So a pick grasps its block off centre (a grasp offset) and a place releases off target (a release
offset). The option's first motion starts from where the arm really is (tracking error carried over).
Physics (sim.simulate_option) then decides what happens, and the state it leaves is what the loop observes.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ... import arm, motion
from ...plan import OptionOutcome, Plan, PlanStep
from ...state import WorldState
from .execute import is_transfer
from .refine import arm_timing, hold, transfer_timing
from .samplers import open_width

DESCENTS = ("grasp", "add_to_stack")  # the sub-actions whose end the error applies to
DRIFT_M = 0.005  # m: a block (or the held block in its grasp) this far from where the plan put it has drifted
BACK_OFF_M = 0.06  # m the arm rises after a failed check
DRIFT_YAW = np.deg2rad(5.0)  # rad, the same for its yaw (a cube's quarter turns are alike)


def _shift(X: np.ndarray, offset: np.ndarray, w: float) -> np.ndarray:
    """The TCP pose X moved by w * (dx, dy) and turned by w * dyaw about world z (about its own position)."""
    a = w * offset[2]
    c, s = np.cos(a), np.sin(a)
    Y = np.array(X, float)
    Y[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ Y[:3, :3]
    Y[:2, 3] += w * offset[:2]
    return Y


def _shifted_path(world, waypoints: np.ndarray, offset: np.ndarray, ramp: bool) -> np.ndarray:
    """The joint path whose TCP follows `waypoints`' TCP shifted by the offset (ramped in from 0 along the
    path if `ramp`), each sample on the IK branch nearest the previous one; MotionError if none reaches."""
    tcp = [world.fk(q) for q in waypoints]
    d = np.concatenate([[0.0], np.cumsum([np.linalg.norm(b[:3, 3] - a[:3, 3]) for a, b in zip(tcp, tcp[1:])])])
    weights = d / d[-1] if (ramp and d[-1] > 0) else np.ones(len(tcp))
    out, q = [], np.asarray(waypoints[0], float)
    for X, w in zip(tcp, weights):
        sols = world.ik(_shift(X, offset, w), q_near=q)
        if not sols:
            raise motion.MotionError("the arm cannot reach the pose the execution error puts it at")
        q = min(sols, key=lambda c: float(np.max(np.abs(c - q))))
        out.append(q)
    return np.array(out)


def noisy_steps(world, state: WorldState, steps: tuple[PlanStep, ...], offset: np.ndarray) -> tuple[PlanStep, ...]:
    """The option's steps as they really run: starting from `state.q`, with `offset` at the descent's end."""
    out, q_now, past = [], np.asarray(state.q, float), False
    for step in steps:
        sub = step.label.split(":")[-1]
        wp = np.array(step.waypoints, float)
        if len(wp) == 1:  # a gripper action: stand where the arm is
            out.append(replace(step, waypoints=q_now[None], trajectory=hold(q_now)))
            continue
        if sub in DESCENTS or past:
            wp = _shifted_path(world, wp, offset, ramp=sub in DESCENTS)
        wp[0] = q_now
        timing = (transfer_timing if is_transfer(step) else arm_timing)(world.robot_description, wp)
        out.append(replace(step, waypoints=wp, trajectory=timing))
        q_now = wp[-1]
        past = past or sub in DESCENTS
    return tuple(out)


def back_off_step(world, state: WorldState, action) -> PlanStep:
    """What the arm does after a failed check (a missed grasp, a protective stop): straight up BACK_OFF_M,
    opening the fingers unless they hold a block, so that the next plan starts clear of the blocks."""
    q = np.asarray(state.q, float)
    X = world.fk(q)
    path = [q]
    for dz in np.linspace(0.0, BACK_OFF_M, 7)[1:]:
        Y = np.array(X)
        Y[2, 3] += dz
        sols = world.ik(Y, q_near=path[-1])
        if not sols:
            break
        path.append(min(sols, key=lambda c: float(np.max(np.abs(c - path[-1])))))
    wp = np.array(path if len(path) > 1 else [q, q])
    labels = action.labels()
    label = labels[0] if action.kind == "place" else labels[-1]  # a sub-action that holds the option's block
    gripper = state.gripper if state.held is not None else open_width(world)
    return PlanStep(action, label, world.fk(wp[-1]), gripper, wp, trajectory=arm_timing(world.robot_description, wp)
                    if len(path) > 1 else hold(q))


def execute_option(world, state: WorldState, steps: tuple[PlanStep, ...], offset) -> OptionOutcome:
    """Run one option's steps in the simulator from `state` with the execution error `offset` (dx, dy, dyaw);
    after a failed check the arm backs off (back_off_step) before the state is observed."""
    from .sim import simulate_option

    action = steps[0].action
    try:
        real = noisy_steps(world, state, tuple(steps), np.asarray(offset, float))
    except motion.MotionError as err:
        return OptionOutcome(state, f"{action}: {err}")
    run = simulate_option(world.problem, Plan((action,), real), state)
    if not run.reason:
        return OptionOutcome(run.state, "", run.frames, run.sim_time_s)
    back = simulate_option(world.problem, Plan((action,), (back_off_step(world, run.state, action),)), run.state)
    frames = run.frames + [(run.sim_time_s + t, s) for t, s in back.frames]
    reason = run.reason + (f"; backing off, {back.reason}" if back.reason else "")
    return OptionOutcome(back.state, reason, frames, run.sim_time_s + back.sim_time_s)


def _yaw_gap(A: np.ndarray, B: np.ndarray) -> float:
    """Yaw between two cube poses, modulo a quarter turn."""
    a = np.arctan2(A[1, 0], A[0, 0]) - np.arctan2(B[1, 0], B[0, 0])
    return float(abs((a + np.pi / 4) % (np.pi / 2) - np.pi / 4))


def state_drift(world, predicted: WorldState, observed: WorldState) -> str:
    """What is farther than DRIFT_M / DRIFT_YAW from where the plan put it: the held block in its grasp,
    or a block at rest ("" when nothing is); the arm's own error is not drift (the next option starts from it)."""
    if predicted.held is not None and observed.held == predicted.held:
        d = float(np.linalg.norm(observed.grasp[:3, 3] - predicted.grasp[:3, 3]))
        turn = _yaw_gap(observed.grasp, predicted.grasp)
        if d > DRIFT_M or turn > DRIFT_YAW:
            return (f"{observed.held} is held {100 * d:.1f} cm and {np.degrees(turn):.0f} deg off the planned grasp")
    for name, P in observed.object_poses.items():
        if name in (observed.held, predicted.held):
            continue
        Q = predicted.object_poses[name]
        d = float(np.linalg.norm(P[:2, 3] - Q[:2, 3]))
        if d > DRIFT_M or _yaw_gap(P, Q) > DRIFT_YAW:
            return f"{name} rests {100 * d:.1f} cm and {np.degrees(_yaw_gap(P, Q)):.0f} deg from where the plan put it"
    return ""
