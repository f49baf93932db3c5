"""OMPL joint-space planning over plain callables: `plan_joint_path(start, goals, state_free=..., edge_free=...)`.

Whole edges go to OMPL through one Python `MotionValidator` (one Python crossing per edge); with
`edge_free=None` OMPL's own DiscreteMotionValidator calls `state_free` at every interpolated state.
All OMPL objects live inside the call (no "nanobind: leaked" at exit).
"""
from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, replace
from typing import Any, Callable, Sequence

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from .core import DEFAULT_MAX_CHECKS, GoalInCollision, JointPath, PlanningTimeout, StartInCollision, path_length

StateFn = Callable[[np.ndarray], bool]
EdgeFn = Callable[[np.ndarray, np.ndarray], bool]

# Geometric planners by name (those the ompl 2.0.1 bindings expose; LazyPRM is not among them).
PLANNERS = ("RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "PRM", "PRMstar", "BITstar", "KPIECE1",
            "BKPIECE1", "LBKPIECE1", "FMT", "BFMT", "AORRTC")
DEFAULT_RANGE = 1.0  # rad: longest tree extension of RRT-like planners (OMPL's default is ~5.8 here)
# PRM and PRM* look for solutions in a second C++ thread, which must not call back into Python (it
# waits for the GIL while the main thread waits for it: a deadlock). They stop on this clock instead
# of the counted budget; the budget still refuses every check past it, so a result never depends on
# the clock unless the cap expires first on a very loaded machine. The default RRTConnect is counted.
THREADED_PLANNERS = ("PRM", "PRMstar")
THREADED_CAP_S = 10.0
# Edge checks the path shortening may spend after the search and OMPL's simplification (counted in the
# query's max_checks like every other check; 0: the old simplification only). See `random_shortcut`.
SHORTCUT_CHECKS = 40

_ompl_quieted = False


def quiet_ompl() -> None:
    global _ompl_quieted
    if not _ompl_quieted:
        ou.setLogLevel(ou.LOG_WARN)
        _ompl_quieted = True


def seed_planning(seed: int) -> None:
    """Reset OMPL's global seed generator: planning calls after it repeat exactly for the same seed.

    OMPL seeds every planner/sampler RNG from one process-wide generator; re-seeding it after
    first use works but logs an error, which is silenced here.
    """
    quiet_ompl()
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed) % 2_147_483_646 + 1)  # OMPL refuses seed 0
    finally:
        ou.setLogLevel(level)


class _EdgeValidator(ob.MotionValidator):
    """OMPL MotionValidator delegating whole edges to a Python callable (holds no SpaceInformation)."""

    def __init__(self, si, edge, counter: list, dim: int) -> None:
        super().__init__(si)
        self._edge = edge
        self._counter = counter
        self._dim = dim

    def checkMotion(self, s1, s2) -> bool:  # noqa: N802 (OMPL's name)
        self._counter[0] += 1
        return bool(self._edge(np.array(s1[0:self._dim]), np.array(s2[0:self._dim])))


def _make_planner(name: str, si, rng_range: float | None):
    cls = getattr(og, name, None)
    if cls is None or name not in PLANNERS:
        raise ValueError(f"unknown OMPL planner {name!r}; available: {', '.join(PLANNERS)}")
    planner = cls(si)
    if rng_range is not None and hasattr(planner, "setRange"):
        planner.setRange(float(rng_range))
    return planner


def _to_state(si, q):
    st = si.allocState()
    st[0:len(q)] = [float(v) for v in q]
    return st


def _path_array(path, dim: int) -> np.ndarray:
    return np.array([s[0:dim] for s in path.getStates()], dtype=float).reshape(-1, dim)


def greedy_shortcut(waypoints: np.ndarray, edge: EdgeFn) -> np.ndarray:
    """Join each kept waypoint straight to the farthest later one whose edge is free (deterministic)."""
    w = np.asarray(waypoints, float)
    out, i = [w[0]], 0
    while i < len(w) - 1:
        j = len(w) - 1
        while j > i + 1 and not edge(w[i], w[j]):
            j -= 1
        out.append(w[j])
        i = j
    return np.array(out)


def _arc_lengths(w: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])


def _point_at(w: np.ndarray, s: np.ndarray, x: float) -> tuple[int, np.ndarray]:
    """Segment index i and the point at arc length x of the polyline w (s: its arc lengths)."""
    i = int(min(max(np.searchsorted(s, x, side="right") - 1, 0), len(w) - 2))
    seg = s[i + 1] - s[i]
    lam = 0.0 if seg <= 0 else min(max((x - s[i]) / seg, 0.0), 1.0)
    return i, w[i] + lam * (w[i + 1] - w[i])


def _uniform(u, low: float, high: float):
    """What `Generator.uniform(low, high)` returns when it draws the standard double(s) u (numpy: low + range * u)."""
    return low + (high - low) * u


_SHORTCUT_BATCH = 128  # draws `random_shortcut` screens at once (any size gives the same result)
_SCREEN_SLACK = 1e-9  # relative to the path's length: far above the rounding gap of a batched and a per-draw norm


def _may_check(w: np.ndarray, s: np.ndarray, a: np.ndarray, off: np.ndarray, min_gain: float,
               snap: float) -> np.ndarray:
    """Which of the draws (a, off) `random_shortcut` may spend an edge check on, for all at once (most draws are
    then skipped without a Python step): False only where the draw's two points lie on one segment, or its gain
    is below `min_gain` by more than the slack and no point's distance to a vertex is within the slack of `snap`.

    The arc lengths, segments and points are those of the per-draw code, operation for operation; only the norms
    are summed another way, which the slack covers many times over.
    """
    total, half = s[-1], len(a)
    b = np.minimum(np.maximum(a + off * total, 0.0), total)
    x = np.concatenate([np.minimum(a, b), np.maximum(a, b)])  # every draw's lower arc length, then its upper
    i = np.minimum(np.maximum(s.searchsorted(x, "right") - 1, 0), len(w) - 2)
    s0, s1, w0, w1 = s[i], s[i + 1], w[i], w[i + 1]  # each point's segment: its ends' arc lengths and vertices
    seg = s1 - s0
    lam = np.minimum(np.maximum(np.divide(x - s0, seg, out=np.zeros_like(x), where=seg > 0), 0.0), 1.0)
    p = w0 + lam[:, None] * (w1 - w0)
    e0, e1 = p - w0, p - w1
    d0, d1 = np.sqrt(np.einsum("ij,ij->i", e0, e0)), np.sqrt(np.einsum("ij,ij->i", e1, e1))
    slack = _SCREEN_SLACK * (1.0 + total)
    near = (np.abs(d0 - snap) <= slack) | (np.abs(d1 - snap) <= slack)
    at0, at1 = d0 <= snap, d1 <= snap  # the lower point snaps to its segment's start first, the upper to its end
    at1[:half] &= ~at0[:half]
    at0[half:] &= ~at1[half:]
    sx = np.where(at0, s0, np.where(at1, s1, x))
    px = np.where(at0[:, None], w0, np.where(at1[:, None], w1, p))
    chord = px[half:] - px[:half]
    gain = sx[half:] - sx[:half] - np.sqrt(np.einsum("ij,ij->i", chord, chord))
    return (i[:half] != i[half:]) & (near[:half] | near[half:] | (gain >= min_gain - slack))


def _hopeless(w: np.ndarray, s: np.ndarray, min_gain: float) -> bool:
    """No pair of points on the polyline can gain `min_gain`: a pair's gain is at most the path's length less
    its chord (the triangle inequality), here below min_gain by more than the screening slack."""
    total = s[-1]
    return bool(total - np.linalg.norm(w[-1] - w[0]) < min_gain - _SCREEN_SLACK * (1.0 + total))


def _draws_until_stop(stop: Callable[[], bool] | None, draws: int, until: int) -> int:
    """How far the draw count runs from `draws` towards `until` when `stop()` is asked before each draw, as
    `random_shortcut` asks it: `until`, or the count at which stop() said to end (None: it never does)."""
    if stop is None:
        return until
    while draws < until and not stop():
        draws += 1
    return draws


def shortcut_ends(w: np.ndarray, s: np.ndarray, a: float, b: float, snap: float, min_gain: float):
    """The shortcut joining arc lengths a <= b of the polyline w (s: its arc lengths): (the path kept before the
    first point, that point, the path kept after the second, that point), each point within `snap` of a vertex
    made that vertex; None when both lie on one segment or the cut would shorten the path by less than
    `min_gain` (such a draw costs no edge check)."""
    ia, pa = _point_at(w, s, a)
    ib, pb = _point_at(w, s, b)
    if ia == ib:
        return None
    head, sa = w[:ia + 1], a  # the path kept before pa (pa snapped to a vertex is that vertex)
    if np.linalg.norm(pa - w[ia]) <= snap:
        head, pa, sa = w[:ia], w[ia], s[ia]
    elif np.linalg.norm(pa - w[ia + 1]) <= snap:
        pa, sa = w[ia + 1], s[ia + 1]
    tail, sb = w[ib + 1:], b  # the path kept after pb
    if np.linalg.norm(pb - w[ib + 1]) <= snap:
        tail, pb, sb = w[ib + 2:], w[ib + 1], s[ib + 1]
    elif np.linalg.norm(pb - w[ib]) <= snap:
        pb, sb = w[ib], s[ib]
    if sb - sa - float(np.linalg.norm(pb - pa)) < min_gain:
        return None
    return head, pa, tail, pb


def random_shortcut(waypoints: np.ndarray, edge: EdgeFn, checks: int, rng: np.random.Generator, *,
                    range_ratio: float = 0.5, min_gain: float = 1e-2, snap: float = 1e-3,
                    stop: Callable[[], bool] | None = None) -> tuple[np.ndarray, int]:
    """Shorten a polyline by joining two random points on it (anywhere on its segments, not only
    at vertices) straight wherever that edge is free; returns (waypoints, edge checks spent).

    At most `checks` edge checks within 20 * `checks` random draws: a pair that would shorten the path
    by less than `min_gain` rad costs none and is not checked. The second point lies within `range_ratio`
    of the path's length from the first. Points within `snap` rad of a vertex become that vertex; `stop()`,
    asked before each draw, true ends it early (the query's budget is spent). Random only through `rng`
    (same generator state, same result), two `uniform` doubles a draw. The draws are screened in batches
    (`_may_check`) and only those that may be checked are evaluated one by one, so the result, the edge and
    stop calls and the generator's state after it are those of evaluating every draw one at a time.
    """
    w = np.asarray(waypoints, float).copy()
    spent, draws, most = 0, 0, 20 * checks
    mark, first, drawn = rng.bit_generator.state, 0, 0  # u: draws first..drawn-1's doubles, drawn from state mark
    u = np.empty((0, 2))
    s = _arc_lengths(w) if len(w) > 2 else None
    hopeless = s is not None and _hopeless(w, s, min_gain)
    screened, queue = 0, deque()  # the draws before `screened` are screened; queue: those that may be checked
    while spent < checks and draws < most and len(w) > 2:
        if hopeless:  # no draw left can be checked: each only asks stop() first
            draws = _draws_until_stop(stop, draws, most)
            break
        if draws == screened:
            if draws == drawn:
                mark, first = rng.bit_generator.state, draws
                u = rng.random((min(_SHORTCUT_BATCH, most - draws), 2))
                drawn = draws + len(u)
            rest = u[draws - first:]
            queue.extend((draws + np.flatnonzero(_may_check(
                w, s, _uniform(rest[:, 0], 0.0, s[-1]), _uniform(rest[:, 1], -range_ratio, range_ratio),
                min_gain, snap))).tolist())
            screened = drawn
        if not queue:  # none of the screened draws left may be checked
            draws = _draws_until_stop(stop, draws, screened)
            if draws < screened:
                break
            continue
        nxt = queue.popleft()
        draws = _draws_until_stop(stop, draws, nxt + 1)  # the draws screened out, then draw nxt
        if draws <= nxt:
            break
        total = s[-1]  # from here on the per-draw evaluation, operation for operation
        a = float(_uniform(u[nxt - first, 0], 0.0, total))
        b = min(max(a + float(_uniform(u[nxt - first, 1], -range_ratio, range_ratio)) * total, 0.0), total)
        a, b = min(a, b), max(a, b)
        cut = shortcut_ends(w, s, a, b, snap, min_gain)
        if cut is None:
            continue
        head, pa, tail, pb = cut
        spent += 1
        if edge(pa, pb):  # the very edge checked joins the path; the draws after it are screened anew
            w = np.vstack([head, pa, pb, tail])
            s = _arc_lengths(w)
            hopeless = _hopeless(w, s, min_gain)
            queue.clear()
            screened = draws
    if drawn != draws:  # drew ahead (or, hopeless, not at all): leave rng where one draw at a time would
        rng.bit_generator.state = mark
        rng.random(2 * (draws - first))
    return w, spent


@dataclass(frozen=True)
class PlannerOptions:
    """How `plan_joint_path` searches: the OMPL planner, the counted check budget, the seed, and how the path
    is simplified and shortened (every field a plain value; same options and seed, same path)."""

    planner: str = "RRTConnect"
    max_checks: int = DEFAULT_MAX_CHECKS  # validity checks (configurations + edges) one query may spend
    seed: int | None = None  # re-seed OMPL first (see seed_planning); None: keep the process's stream
    simplify: bool = True
    resolution: float = 0.02  # rad between OMPL's own state checks along an edge (without edge_free)
    rng_range: float | None = DEFAULT_RANGE
    stop_at_first: bool = True
    try_straight: bool = True  # the straight joint line first, when free
    shortcut_checks: int = SHORTCUT_CHECKS  # edge checks random_shortcut may spend after certification


def plan_joint_path(
    start: np.ndarray,
    goals: np.ndarray | Sequence[np.ndarray],
    *,
    state_free: StateFn,
    edge_free: EdgeFn | None,
    lower: np.ndarray,
    upper: np.ndarray,
    certify_edge: EdgeFn | None = None,
    strict_edge: EdgeFn | None = None,
    shortcut_edge: EdgeFn | None = None,
    options: PlannerOptions | None = None,
    **settings: Any,
) -> JointPath:
    """A collision-free joint path from `start` to one of `goals` (any of them), simplified.

    `edge_free(q1, q2)` validates whole edges; with None, OMPL checks `state_free` every
    `resolution` rad along each edge. With `certify_edge`, every returned edge is re-checked by
    it (`certified=True`); an edge failing it is re-planned locally with edges that must pass
    both (`strict_edge`, default certify_edge; `attempts` counts these repairs + 1).
    The (certified) path is then shortened by `random_shortcut` with up to `shortcut_checks` more
    edge checks of `shortcut_edge` (default edge_free; e.g. a check with a safety padding), counted in
    the budget (`extras["shortcut_checks"]`; 0: none); the shortened path replaces it only if each
    of its new edges passes `certify_edge` too (else `extras["shortcut_rejected"]`).
    `options` (PlannerOptions; any of its fields may also be given by keyword, `seed=3`) says how to search;
    `seed` re-seeds OMPL (see `seed_planning`). The work is bounded by `max_checks` validity checks
    (configurations + edges, counted; no clock), so the same query and seed give the same path under
    any machine load. Raises StartInCollision, GoalInCollision, PlanningTimeout (budget spent).
    """
    opts = replace(options or PlannerOptions(), **settings)
    planner, max_checks, seed, simplify = opts.planner, opts.max_checks, opts.seed, opts.simplify
    resolution, rng_range = opts.resolution, opts.rng_range
    stop_at_first, try_straight = opts.stop_at_first, opts.try_straight
    shortcut_checks = opts.shortcut_checks
    t0 = time.perf_counter()
    quiet_ompl()
    if seed is not None:
        seed_planning(seed)
    start = np.asarray(start, float).reshape(-1)
    dim = len(start)
    goal_arr = _goal_rows(goals, dim)
    lower, upper = np.asarray(lower, float).reshape(-1), np.asarray(upper, float).reshape(-1)
    if len(lower) != dim or len(upper) != dim:
        raise ValueError(f"the joint limits need the start's {dim} joint values: lower has {len(lower)}, "
                         f"upper {len(upper)}")
    n_state = [0]
    n_edge = [0]

    def spent() -> bool:
        return n_state[0] + n_edge[0] >= max_checks

    def sfree(q: np.ndarray) -> bool:
        n_state[0] += 1
        return bool(state_free(q))

    def sfree_budget(q: np.ndarray) -> bool:  # once the budget is spent OMPL only simplifies: refuse
        return not spent() and sfree(q)

    def budgeted(fn: EdgeFn | None) -> EdgeFn | None:
        if fn is None:
            return None
        return lambda a, b: not spent() and bool(fn(a, b))

    if not (np.all(start >= lower) and np.all(start <= upper)):
        raise StartInCollision(f"start outside the joint limits: {np.round(start, 3).tolist()}")
    if not sfree(start):
        raise StartInCollision(f"start in collision: q={np.round(start, 3).tolist()}")
    inside = [g for g in goal_arr if np.all(g >= lower) and np.all(g <= upper)]
    valid = [g for g in inside if sfree(g)]
    if not valid:
        n = len(goal_arr)
        if not inside:
            raise GoalInCollision(f"goal invalid: all {n} goal configurations lie outside the joint limits")
        raise GoalInCollision(f"goal in collision: all {n} goal configuration{'s' if n > 1 else ''} collide")
    valid.sort(key=lambda g: float(np.linalg.norm(g - start)))

    args = (lower, upper, planner, simplify, resolution, rng_range, stop_at_first)
    extras = {"shortcut_checks": 0}
    w, before, name = _solve_once(start, valid, sfree_budget, budgeted(edge_free), n_edge, spent, try_straight,
                                  *args)
    if w is None:
        raise PlanningTimeout(f"no path found by {planner} within {max_checks} validity checks")
    certified, t_cert, repairs = False, 0.0, 0
    if certify_edge is not None:
        tc = time.perf_counter()
        bad = [i for i in range(len(w) - 1) if not certify_edge(w[i], w[i + 1])]
        t_cert = time.perf_counter() - tc
        if bad:  # re-plan each rejected edge locally with edges that must also pass certification
            base, cert = edge_free, strict_edge or certify_edge
            strict = (lambda a, b: bool(cert(a, b))) if base is None else (
                lambda a, b: bool(base(a, b)) and bool(cert(a, b)))
            for i in reversed(bad):
                sub = None
                if not spent():
                    sub, _, _ = _solve_once(w[i], [w[i + 1]], sfree_budget, budgeted(strict), n_edge, spent,
                                            False, *args)
                if sub is None:
                    raise PlanningTimeout(f"no certified path within {max_checks} validity checks: an edge of "
                                          f"the {planner} path failed certification and could not be re-planned")
                tc = time.perf_counter()
                if not all(certify_edge(a, b) for a, b in zip(sub[:-1], sub[1:])):  # independent re-check
                    raise PlanningTimeout("re-planned edge failed certification")  # cannot happen: strict edges
                t_cert += time.perf_counter() - tc
                w = np.concatenate([w[:i + 1], sub[1:-1], w[i + 1:]])
                repairs += 1
        certified = True
    if simplify and shortcut_checks > 0 and len(w) > 2 and not spent():
        w = _shorten(w, shortcut_edge or edge_free, sfree, resolution, certify_edge, shortcut_checks, n_edge,
                     spent, extras)
        t_cert += extras.get("shortcut_certify_time_s", 0.0)
    return JointPath(w, name, time.perf_counter() - t0, n_edge[0], n_state[0], before, path_length(w),
                     certified, t_cert, 1 + repairs, extras)


def _goal_rows(goals: np.ndarray | Sequence[np.ndarray], dim: int) -> np.ndarray:
    """The goals (one configuration, or several) as a (K, dim) array; a ValueError names a goal that is not dim
    joint values long (dim: the start's), rather than letting a reshape pair the joints up wrongly."""
    rows = [goals] if len(goals) and np.ndim(goals[0]) == 0 else list(goals)
    rows = [np.asarray(g, float).reshape(-1) for g in rows]
    for k, g in enumerate(rows):
        if len(g) != dim:
            raise ValueError(f"goal {k} has {len(g)} joint values, the start {dim}: every goal needs the start's "
                             f"{dim}")
    return np.array(rows).reshape(-1, dim)


def _shorten(w, edge, sfree, resolution, certify, checks, n_edge, spent, extras):
    """`random_shortcut` on a (certified) path, its edge checks counted in n_edge; the result only if
    every new edge passes `certify` (when given)."""
    if edge is None:  # per-state checks every `resolution` rad, as OMPL's discrete validator would
        def edge(a, b):
            n = max(1, int(np.ceil(float(np.linalg.norm(b - a)) / resolution)))
            return all(sfree(a + (b - a) * k / n) for k in range(1, n + 1))

    def counted(a, b):
        if spent():
            return False
        n_edge[0] += 1
        return bool(edge(a, b))

    t = time.perf_counter()
    rng = np.random.default_rng(ou.RNG().uniformInt(0, 2**31 - 2))  # seeded through seed_planning
    short, n = random_shortcut(w, counted, checks, rng, stop=spent)
    extras.update(shortcut_checks=n, length_before_shortcut=path_length(w), shortcut_rejected=False)
    if certify is not None and not (len(short) == len(w) and np.array_equal(short, w)):
        old = {(a.tobytes(), b.tobytes()) for a, b in zip(w[:-1], w[1:])}
        new = [(a, b) for a, b in zip(short[:-1], short[1:]) if (a.tobytes(), b.tobytes()) not in old]
        tc = time.perf_counter()
        if not all(certify(a, b) for a, b in new):
            extras["shortcut_rejected"] = True
            short = w
        extras["shortcut_certify_time_s"] = time.perf_counter() - tc
    extras["shortcut_time_s"] = time.perf_counter() - t
    return short


def _solve_once(start, goals, sfree, edge, n_edge, spent, try_straight, lower, upper, planner, simplify,
                resolution, rng_range, stop_at_first):
    """One OMPL query; returns (waypoints, length before simplification, planner name) or Nones."""
    dim = len(start)
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for i in range(dim):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: sfree(np.array(s[0:dim])))
    if edge is not None:
        si.setMotionValidator(_EdgeValidator(si, edge, n_edge, dim))
    else:
        si.setStateValidityCheckingResolution(resolution / space.getMaximumExtent())
    si.setup()

    if edge is not None:
        def check(a, b):
            n_edge[0] += 1
            return bool(edge(a, b))
    else:  # OMPL's DiscreteMotionValidator; its motions are counted from si at the end
        def check(a, b):
            return bool(si.checkMotion(_to_state(si, a), _to_state(si, b)))

    try:
        return _search(si, start, goals, check, planner, spent, simplify, rng_range, stop_at_first,
                       try_straight)
    finally:
        if edge is None:
            n_edge[0] += int(si.getCheckedMotionCount())


def _search(si, start, goals, check, planner, spent, simplify, rng_range, stop_at_first, try_straight):
    if try_straight and check(start, goals[0]):
        w = np.array([start, goals[0]])
        return w, path_length(w), "direct"
    if spent():
        return None, 0.0, planner

    pdef = ob.ProblemDefinition(si)
    pdef.addStartState(_to_state(si, start))
    goal = ob.GoalStates(si)
    for g in goals:
        goal.addState(_to_state(si, g))
    pdef.setGoal(goal)
    if stop_at_first:  # asymptotically optimal planners stop at their first solution too
        objective = ob.PathLengthOptimizationObjective(si)
        objective.setCostThreshold(objective.infiniteCost())
        pdef.setOptimizationObjective(objective)
    pl = _make_planner(planner, si, rng_range)
    pl.setProblemDefinition(pdef)
    pl.setup()
    ptc = (ob.timedPlannerTerminationCondition(THREADED_CAP_S) if planner in THREADED_PLANNERS
           else ob.PlannerTerminationCondition(spent))  # counted work, never the clock
    if stop_at_first:
        ptc = ob.plannerOrTerminationCondition(ptc, ob.exactSolnPlannerTerminationCondition(pdef))
    pl.solve(ptc)
    if not pdef.hasExactSolution():
        return None, 0.0, planner
    path = pdef.getSolutionPath()
    w = _path_array(path, len(start))
    before = path_length(w)
    if simplify and len(w) > 2:
        ps = og.PathSimplifier(si)
        ps.reduceVertices(path)
        ps.collapseCloseVertices(path)
        ps.reduceVertices(path)
        ps.partialShortcutPath(path)
        ps.reduceVertices(path)
        w = greedy_shortcut(_path_array(path, len(start)), check)
        del ps
    # OMPL may return goal/start copies with rounding; pin the ends to the exact inputs.
    w[0] = start
    w[-1] = min(goals, key=lambda g: float(np.linalg.norm(g - w[-1])))
    del path, pl, pdef, goal
    return w, before, planner
