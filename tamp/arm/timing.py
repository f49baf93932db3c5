"""Time parameterization: Drake Toppra on a C2 spline hugging the joint polyline, sampled at dt.

The polyline is densified (knots every `knot_spacing` rad) and interpolated by a clamped cubic
spline with continuous second derivatives, so it slows at corners (Toppra on the raw polyline
would not) while staying within a few mrad of the certified path. `check`, when given, re-checks
the sampled trajectory; if it fails the knots are made denser, and as a last resort each segment
is run rest-to-rest exactly along the polyline.
"""
from __future__ import annotations

import functools
from typing import Callable

import numpy as np
from pydrake.multibody.optimization import CalcGridPointsOptions, Toppra
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RevoluteJoint, SpatialInertia
from pydrake.trajectories import PathParameterizedTrajectory, PiecewisePolynomial

from ..motion.core import MotionError
from ..motion.trajectory import Trajectory

LIMIT_TOL = 1e-3  # relative slack allowed on sampled velocities/accelerations


@functools.lru_cache(maxsize=4)
def _chain_plant(dof: int) -> MultibodyPlant:
    """A bare chain of `dof` revolute joints: Toppra only needs the dimension for joint limits."""
    plant = MultibodyPlant(0.0)
    parent = plant.world_body()
    for i in range(dof):
        body = plant.AddRigidBody(f"l{i}", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
        plant.AddJoint(RevoluteJoint(f"j{i}", parent.body_frame(), body.body_frame(), [0.0, 0.0, 1.0]))
        parent = body
    plant.Finalize()
    return plant


def _dedupe(w: np.ndarray) -> np.ndarray:
    keep = [0] + [i for i in range(1, len(w)) if np.linalg.norm(w[i] - w[i - 1]) > 1e-9]
    return w[keep]


def _densify(w: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    pts = [w[0]]
    for a, b in zip(w[:-1], w[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / h)))
        pts.extend(a + (b - a) * k / n for k in range(1, n + 1))
    pts = np.array(pts)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return s, pts


def _toppra(path, vmax: np.ndarray, amax: np.ndarray):
    opts = CalcGridPointsOptions()
    opts.max_seg_length = 0.05
    opts.min_points = 50
    grid = Toppra.CalcGridPoints(path, opts)
    toppra = Toppra(path, _chain_plant(len(vmax)), grid)
    toppra.AddJointVelocityLimit(-vmax, vmax)
    toppra.AddJointAccelerationLimit(-amax, amax)
    s_of_t = toppra.SolvePathParameterization()
    if s_of_t is None:
        raise MotionError("time parameterization failed: Toppra found no feasible path velocity", kind="timing")
    return PathParameterizedTrajectory(path, s_of_t)


def _sample(traj, T: float, dt: float, k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples of traj stretched in time by k >= 1 (velocities scale by 1/k)."""
    n = max(1, int(np.ceil(k * T / dt - 1e-9)))
    t = np.linspace(0.0, k * T, n + 1)  # uniform steps of at most dt
    tau = np.minimum(t / k, T)
    q = np.array([traj.value(x).ravel() for x in tau])
    qd = np.array([traj.EvalDerivative(x, 1).ravel() for x in tau]) / k
    return t, q, qd


def _limit_ratio(traj, T: float, vmax: np.ndarray, amax: np.ndarray, n: int) -> float:
    tau = np.linspace(0.0, T, n)
    v = np.array([traj.EvalDerivative(x, 1).ravel() for x in tau])
    a = np.array([traj.EvalDerivative(x, 2).ravel() for x in tau])
    return max(1.0, float(np.max(np.abs(v) / vmax)), float(np.sqrt(np.max(np.abs(a) / amax))))


def _deviation(q: np.ndarray, w: np.ndarray) -> float:
    """Largest distance of the samples q from the polyline w."""
    a, b = w[:-1][None], w[1:][None]
    ab = b - a
    lam = np.clip(np.einsum("mkj,mkj->mk", q[:, None] - a, ab) / np.maximum(np.einsum("mkj,mkj->mk", ab, ab), 1e-18), 0, 1)
    d = np.linalg.norm(q[:, None] - (a + lam[..., None] * ab), axis=2)
    return float(d.min(axis=1).max())


def _rest_to_rest(w: np.ndarray, vmax: np.ndarray, amax: np.ndarray, dt: float) -> Trajectory:
    """Each segment a trapezoidal rest-to-rest move exactly along the polyline (the fallback)."""
    ts, qs, qds, t0 = [0.0], [w[0]], [np.zeros(w.shape[1])], 0.0
    for a, b in zip(w[:-1], w[1:]):
        d = b - a
        nz = np.abs(d) > 0
        vs = float(np.min(vmax[nz] / np.abs(d[nz])))
        acc = float(np.min(amax[nz] / np.abs(d[nz])))
        ta = vs / acc
        if acc * ta * ta >= 1.0:  # triangular profile
            ta, vs, tc = np.sqrt(1.0 / acc), np.sqrt(acc), 0.0
        else:
            tc = (1.0 - acc * ta * ta) / vs
        T = 2 * ta + tc
        n = max(1, int(np.ceil(T / dt)))
        for x in np.linspace(0, T, n + 1)[1:]:
            if x < ta:
                s, sd = 0.5 * acc * x * x, acc * x
            elif x < ta + tc:
                s, sd = 0.5 * acc * ta * ta + vs * (x - ta), vs
            else:
                r = T - x
                s, sd = 1.0 - 0.5 * acc * r * r, acc * r
            ts.append(t0 + x)
            qs.append(a + min(s, 1.0) * d)
            qds.append(sd * d)
        qs[-1], qds[-1] = b.copy(), np.zeros(w.shape[1])
        t0 += T
    return Trajectory(np.array(ts), np.array(qs), np.array(qds), 0.0, "rest-to-rest")


def time_parameterize(
    waypoints: np.ndarray,
    vmax: float | np.ndarray,
    amax: float | np.ndarray,
    dt: float = 0.02,
    *,
    knot_spacing: float = 0.05,
    check: Callable[[np.ndarray], bool] | None = None,
) -> Trajectory:
    """Time-optimal (Toppra) rest-to-rest trajectory through the waypoints, sampled every dt.

    Starts and ends exactly at the first and last waypoint with zero velocity; sampled joint
    velocities and accelerations stay within vmax/amax (per joint, or one for all: a robot description's
    `max_velocity` and `max_acceleration`). `check(q_samples) -> bool`, e.g. a
    certifier, must accept the sampled polyline or the knots are densified (then rest-to-rest).
    """
    w = np.asarray(waypoints, float)
    dof = w.shape[-1]
    w = _dedupe(w.reshape(-1, dof))
    vmax = np.broadcast_to(np.asarray(vmax, float), (dof,)).copy()
    amax = np.broadcast_to(np.asarray(amax, float), (dof,)).copy()
    if len(w) == 1:
        return Trajectory(np.zeros(1), w.copy(), np.zeros((1, dof)), 0.0, "still")
    h = knot_spacing
    for _ in range(3):
        s, pts = _densify(w, h)
        d0 = (w[1] - w[0]) / np.linalg.norm(w[1] - w[0])
        d1 = (w[-1] - w[-2]) / np.linalg.norm(w[-1] - w[-2])
        path = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(s, pts.T, d0.reshape(dof, 1), d1.reshape(dof, 1))
        traj = _toppra(path, vmax, amax)
        T = traj.end_time() - traj.start_time()
        k = _limit_ratio(traj, T, vmax, amax, max(200, int(4 * T / dt)))
        k = 1.0 if k <= 1.0 + LIMIT_TOL else k * (1.0 + LIMIT_TOL)
        t, q, qd = _sample(traj, T, dt, k)
        q[0], q[-1] = w[0], w[-1]
        qd[0], qd[-1] = 0.0, 0.0
        if check is None or check(q):
            return Trajectory(t, q, qd, _deviation(q, w), "spline")
        h /= 3.0
    out = _rest_to_rest(w, vmax, amax, dt)
    if check is not None and not check(out.q):
        raise MotionError("time parameterization failed: even the exact rest-to-rest samples fail the check", kind="timing")
    return out
