"""Certification: a continuous, independent re-check that a joint-space polyline touches nothing.

Conservative advancement (the scheme behind FCL's continuous collision) on the World's own
Drake geometry. Along an edge q(t) = q1 + t (q2 - q1), a robot point on body B moves (relative to
the environment, or to another robot body A) by at most sum_j R[j,B] |dq_j| t, where R[j,B]
bounds the distance of B's geometry from joint j (a fixed, configuration-free chain bound). So if
every pair's signed distance (Drake `CalcRobotClearance`) exceeds its motion bound, the whole
interval is free: the edge is walked in such provably free steps, with no sampling gaps.
"""
from __future__ import annotations

import weakref
from typing import TYPE_CHECKING

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, Role, Sphere
from pydrake.multibody.tree import BodyIndex, PrismaticJoint


if TYPE_CHECKING:
    from ..state import WorldState
    from .world import ArmWorld

INFLUENCE = 0.05  # m: pairs farther apart than this are bounded together (cheaper clearance query)
MIN_CLEARANCE = 1e-5  # m: closer than this counts as contact (signed-distance tolerance)
PROBE_AFTER = 10  # steps into an edge, start probing ahead for the contact the advance is slowing at
PROBE_DEPTH = 2e-4  # m: how deep past the predicted contact that probe looks
MAX_STEPS = 2000  # per edge: past this (a long graze) an edge is reported as not certifiable

_models: "weakref.WeakKeyDictionary[World, _ReachModel]" = weakref.WeakKeyDictionary()


def _circumradius(shape) -> float:
    """Radius of a sphere about the shape's origin that contains it."""
    if isinstance(shape, Box):
        return 0.5 * float(np.linalg.norm([shape.width(), shape.depth(), shape.height()]))
    if isinstance(shape, Cylinder):
        return float(np.hypot(shape.radius(), shape.length() / 2))
    if isinstance(shape, Sphere):
        return float(shape.radius())
    if isinstance(shape, Capsule):
        return float(shape.radius() + shape.length() / 2)
    if isinstance(shape, Ellipsoid):
        return float(max(shape.a(), shape.b(), shape.c()))
    if isinstance(shape, (Mesh, Convex)):  # (a robot model's link meshes: the Panda's) its convex hull's farthest vertex
        hull = shape.GetConvexHull()
        return float(max(np.linalg.norm(hull.vertex(i)) for i in range(hull.num_vertices())))
    raise NotImplementedError(f"certification has no bound for {type(shape).__name__} geometry")


class _ReachModel:
    """Per-World kinematic bounds: for each robot body, its arm-joint ancestry and reach R[j, B]."""

    def __init__(self, world: "ArmWorld") -> None:
        plant = world.plant
        inspector = world.diagram.scene_graph().model_inspector()
        nb = plant.num_bodies()
        robot = set()
        for inst in world.checker.robot_model_instances():
            robot.update(int(b) for b in plant.GetBodyIndices(inst))
        inbound = {}
        for ji in plant.GetJointIndices():
            j = plant.get_joint(ji)
            inbound[int(j.child_body().index())] = j
        arm = [plant.GetJointByName(n) for n in world.robot_description.joint_names]
        dof = len(arm)
        arm_child = {int(j.child_body().index()): k for k, j in enumerate(arm)}

        def anchor(b: int) -> np.ndarray:
            j = inbound.get(b)
            return np.zeros(3) if j is None else j.frame_on_child().GetFixedPoseInBodyFrame().translation()

        offset = {}  # |o_B - o_parent| (+ prismatic travel), the anchors of consecutive joints
        parent = {}
        for b, j in inbound.items():
            p = int(j.parent_body().index())
            parent[b] = p
            o_in_p = j.frame_on_parent().GetFixedPoseInBodyFrame().translation()
            travel = 0.0
            if isinstance(j, PrismaticJoint):
                travel = float(np.max(np.abs(np.r_[j.position_lower_limits(), j.position_upper_limits()])))
            offset[b] = float(np.linalg.norm(o_in_p - anchor(p))) + travel

        self._geometry_reach = {}
        for b in robot:
            fid = plant.GetBodyFrameIdOrThrow(BodyIndex(b))
            o = anchor(b)
            r = 0.0
            for gid in inspector.GetGeometries(fid, Role.kProximity):
                X = inspector.GetPoseInFrame(gid)
                r = max(r, float(np.linalg.norm(X.translation() - o)) + _circumradius(inspector.GetShape(gid)))
            self._geometry_reach[b] = r
        self._anchor = {b: anchor(b) for b in robot}

        # chain[b, j]: bound on |o_j - o_b| for body b downstream of arm joint j (mask[b, j])
        self.robot = sorted(robot)
        self.nb = nb
        self.mask = np.zeros((nb, dof), bool)
        self.chain = np.zeros((nb, dof))
        for b in robot:
            cur, total = b, 0.0
            while cur in inbound:
                if cur in arm_child:
                    k = arm_child[cur]
                    self.mask[b, k] = True
                    self.chain[b, k] = total
                total += offset.get(cur, 0.0)
                cur = parent[cur]
        self.arm_idx = np.array([j.position_start() for j in arm])
        self._held_key = object()
        self._coef = None
        self._plant = plant

    def coefficients(self, world: "ArmWorld", state: "WorldState") -> np.ndarray:
        """(nb, nb, dof): motion bound of each (robot body, other body) pair per rad of each joint."""
        # (a world may size the held object's shape by its `held_padding`: the bound follows it)
        key = None if state.held is None else (state.held, state.grasp.tobytes(), getattr(world, "held_padding", 0.0))
        if key == self._held_key and self._coef is not None:
            return self._coef
        world.collision_free(state.q, state)  # attaches the held object's shape in the checker
        plant = self._plant
        reach = dict(self._geometry_reach)
        for descs in world.checker.GetAllAddedCollisionShapes().values():
            for d in descs:
                body = plant.GetBodyByName(d.body_name(), plant.GetModelInstanceByName(d.model_instance_name()))
                b = int(body.index())
                r = float(np.linalg.norm(d.pose_in_body().translation() - self._anchor[b])) + _circumradius(d.shape())
                reach[b] = max(reach.get(b, 0.0), r)
        R = np.zeros((self.nb, self.mask.shape[1]))
        for b in self.robot:
            R[b] = np.where(self.mask[b], self.chain[b] + reach.get(b, 0.0), 0.0)
        coef = np.repeat(R[:, None, :], self.nb, axis=1)  # robot body vs environment body
        for a in self.robot:
            for b in self.robot:
                only_b = self.mask[b] & ~self.mask[a]
                only_a = self.mask[a] & ~self.mask[b]
                coef[a, b] = np.where(only_b, R[b], 0.0) + np.where(only_a, R[a], 0.0)
        self._coef, self._held_key = coef, key
        return coef


def _model(world: "ArmWorld") -> _ReachModel:
    m = _models.get(world)
    if m is None:
        m = _models[world] = _ReachModel(world)
    return m


def certify_edge(world: "ArmWorld", q1: np.ndarray, q2: np.ndarray, state: "WorldState", *,
                 influence: float = INFLUENCE, max_steps: int = MAX_STEPS, stats: dict | None = None) -> bool:
    """True when the whole straight joint segment q1 -> q2 is provably collision-free.

    False when it is not, or when proving it would take more than `max_steps` clearance queries.
    """
    q1, q2 = np.asarray(q1, float), np.asarray(q2, float)
    if not world.collision_free(q1, state):  # also attaches this state's held object in the checker
        _count(stats, 1)
        return False
    return _walk(world, q1, q2, state, None, influence, max_steps, stats)[0]


def _walk(world: "ArmWorld", q1: np.ndarray, q2: np.ndarray, state: "WorldState", start, influence: float,
          max_steps: int, stats: dict | None) -> tuple[bool, object]:
    """Walk q1 -> q2 in provably free steps: (certified, the clearance at q2). `start`: the clearance
    already computed at q1 (a polyline's previous edge ends there), or None to compute it."""
    model = _model(world)
    coef = model.coefficients(world, state)
    rates = coef @ np.abs(q2 - q1)  # (nb, nb): bound on each pair's approach over the whole edge
    rmax = float(rates.max())
    checker = world.checker
    t, steps, cl = 0.0, 0, start
    while True:
        steps += 1
        if steps > max_steps:
            _count(stats, steps)
            return False, None
        if cl is None:
            q = q2 if t >= 1.0 else q1 + t * (q2 - q1)
            cl = checker.CalcRobotClearance(world.positions(q, state), influence)
        d = cl.distances()
        dt = influence / rmax if rmax > 0 else np.inf
        if len(d):
            r = rates[[int(i) for i in cl.robot_indices()], [int(i) for i in cl.other_indices()]]
            moving = r > 0
            if np.any(d <= 0.0) or np.any(d[moving] <= MIN_CLEARANCE):
                _count(stats, steps)
                return False, None
            if np.any(moving):
                step = np.where(moving, d / np.where(moving, r, 1.0), np.inf)  # no pair can close its gap
                i = int(np.argmin(step))
                dt = min(dt, float(step[i]))
                if steps > PROBE_AFTER and _probe_hits(world, state, model, cl, i, d[i], q1, q2, t):
                    _count(stats, steps)
                    return False, None
        if t >= 1.0:
            _count(stats, steps)
            return True, cl
        t, cl = min(1.0, t + dt), None


def _probe_hits(world, state, model, cl, i, d, q1, q2, t) -> bool:
    """Stalled near a contact: test the configuration where the closest pair's distance,
    extrapolated linearly (clearance Jacobian), is PROBE_DEPTH deep. True: a real collision there."""
    rate = float(cl.jacobians()[i, model.arm_idx] @ (q2 - q1))
    if rate >= 0.0:
        return False
    t_hit = t + (d + PROBE_DEPTH) / -rate
    return t_hit <= 1.0 and not world.collision_free(q1 + t_hit * (q2 - q1), state)


def _count(stats: dict | None, steps: int) -> None:
    if stats is not None:
        stats["samples"] = stats.get("samples", 0) + steps
        stats["edges"] = stats.get("edges", 0) + 1


def certify_path(world: "ArmWorld", waypoints: np.ndarray, state: "WorldState", *, stats: dict | None = None) -> bool:
    """True when the whole polyline is provably collision-free (a one-point path: its config). It is walked as
    one motion (`_walk_polyline`): a clearance query covers as much of the path as its distances bound, across
    vertices, so a densely sampled trajectory is not queried at every sample."""
    w = np.asarray(waypoints, float)
    w = w.reshape(-1, w.shape[-1])
    if not world.collision_free(w[0], state):  # also attaches this state's held object in the checker
        _count(stats, 1)
        return False
    if len(w) == 1:
        return _walk(world, w[0], w[0], state, None, INFLUENCE, MAX_STEPS, stats)[0]
    return _walk_polyline(world, w, state, INFLUENCE, MAX_STEPS, stats)


LOOKAHEAD = 16  # vertices ahead a step of `_walk_polyline` may reach


def _walk_polyline(world: "ArmWorld", w: np.ndarray, state: "WorldState", influence: float, max_steps: int,
                   stats: dict | None) -> bool:
    """`_walk` along a polyline w (V, dof): from each clearance query, advance to where the first pair could
    close its gap, by the same chain bound summed over the joints' absolute motion along the path (each
    joint's |dq| adds up edge after edge, so the bound holds across vertices). The path's end is always
    queried; at most `max_steps` queries within one edge, and the stalled-near-contact probe of `_walk`."""
    model = _model(world)
    coef = model.coefficients(world, state)  # (nb, nb, dof)
    flat = coef.reshape(-1, coef.shape[-1])
    rows = np.unique(flat[np.any(flat > 0, axis=1)], axis=0)  # the distinct bounds: every pair beyond `influence`
    motion = np.vstack([np.zeros(w.shape[1]), np.cumsum(np.abs(np.diff(w, axis=0)), axis=0)])  # (V, dof)
    checker = world.checker
    last = len(w) - 1
    e, t = 0, 0.0  # the walk stands on edge e at fraction t (e == last: on the end vertex)
    edge_steps, total = 0, 0
    while True:
        edge_steps += 1
        total += 1
        if edge_steps > max_steps:
            _count(stats, total)
            return False
        q = w[e] + t * (w[e + 1] - w[e]) if e < last else w[last]
        cl = checker.CalcRobotClearance(world.positions(q, state), influence)
        d = cl.distances()
        pair = None
        if len(d):
            pair = coef[np.asarray(cl.robot_indices(), int), np.asarray(cl.other_indices(), int)]  # (P, dof)
            moving = pair @ np.abs(w[e + 1] - w[e]) > 0 if e < last else np.zeros(len(d), bool)
            if np.any(d <= 0.0) or np.any(d[moving] <= MIN_CLEARANCE):
                _count(stats, total)
                return False
        if e == last:
            _count(stats, total)
            return True
        # row 0: here; row j >= 1: vertex e + j. Each bound's approach grows along the rows (joint motion so far)
        at = motion[e] + t * (motion[e + 1] - motion[e])
        ahead = np.vstack([at, motion[e + 1:min(last, e + LOOKAHEAD) + 1]]) - at
        stop, binding = (len(ahead) - 1, 0.0), None  # (row j, fraction f towards row j + 1)
        bounds = [(rows @ ahead.T, np.full(len(rows), influence), False)]
        if pair is not None:
            bounds.append((pair @ ahead.T, d, True))
        for grow, room, reported in bounds:
            over = grow > room[:, None]
            if not over.any():
                continue
            hit = np.nonzero(over.any(axis=1))[0]
            k = over[hit].argmax(axis=1)  # each bound's first row past its room: >= 1 (grow is 0 at row 0)
            a, b = grow[hit, k - 1], grow[hit, k]
            f = (room[hit] - a) / (b - a)  # where in the segment before that row it runs out
            n = int(np.lexsort((f, k))[0])  # the earliest of them: lowest row, then lowest fraction
            here = (int(k[n]) - 1, float(f[n]))
            if here < stop:
                stop, binding = here, (int(hit[n]) if reported else None)
        j, f = stop
        if j == 0:  # the step ends in the current edge
            if edge_steps > PROBE_AFTER and binding is not None and \
                    _probe_hits(world, state, model, cl, binding, d[binding], w[e], w[e + 1], t):
                _count(stats, total)
                return False
            t = t + f * (1.0 - t)
            if t >= 1.0:
                e, t, edge_steps = e + 1, 0.0, 0
        else:
            e, t, edge_steps = e + j, f, 0
