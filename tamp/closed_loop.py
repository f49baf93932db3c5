"""Closed-loop execution: run a plan option by option with execution noise, look again after each
option, and re-plan from what is there when the option failed or the world drifted from the plan.

    python -m tamp.solve PROBLEM --execute closed-loop|open-loop [--noise XY,YAW] [--max-replans N]

Each option runs through the domain's `execute_option` (stacking: Drake's simulator from the current
simulated state, with the error drawn from `ExecutionNoise` with the episode's seed). The state it leaves
is observed as the planner always observes: the search hands the sampler `sampler_observation` (for the
learned sampler, the camera image and the robot's own state). The option's effect is checked against the
plan: the domain's symbolic state must be the planned one and `state_drift` must find nothing off; if
either fails (or the option stopped early), closed-loop re-plans from the observed state, up to
`max_replans` times (past that a drift is carried on with, a failure ends the episode). Open-loop executes the first plan blind with the same noise, as a baseline.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import motion
from .cli import EXIT_FAILED, EXIT_OK, UserError
from .errors import ParameterError
from .registry import domain_of
from .plan import ExecutionNoise, Plan, SearchStats
from .protocol import GoalSampler
from .search import SEARCHES, SearchConfig, check_search

MODES = ("closed-loop", "open-loop")
DEFAULT_MAX_REPLANS = 3


@dataclass(frozen=True)
class ExecutedOption:
    """One executed option: what it was, the error it ran with, and how its effect compared with the plan."""

    index: int
    option: str
    offset: tuple[float, float, float]  # (dx m, dy m, dyaw rad) of execution error
    verdict: str  # "as planned" | "drifted" | "failed"
    why: str  # what went wrong ("" as planned)
    t_start_s: float  # executed time at its start (the episode's clock)
    duration_s: float


@dataclass(frozen=True)
class Replan:
    """A re-plan: after which executed option, why, and what it found."""

    after_option: int
    why: str
    t_s: float  # the episode's clock when it happened
    solved: bool
    options: tuple[str, ...]
    plan_time_s: float
    reason: str = ""  # why no plan, if none


@dataclass(eq=False)
class Episode:
    """A whole executed run: success, why not, every option executed and every re-plan, its frames."""

    problem: str
    seed: int
    sampler: str
    mode: str
    noise: ExecutionNoise
    max_replans: int
    success: bool = False
    reason: str = ""
    executed: list[ExecutedOption] = field(default_factory=list)
    replans: list[Replan] = field(default_factory=list)
    first_plan: tuple[str, ...] = ()
    frames: list = field(default_factory=list)  # (t, WorldState) of the whole run, for viz
    stats: SearchStats = field(default_factory=SearchStats)
    wall_s: float = 0.0


class _Planner:
    """Plans from a state with one world, sampler and refiner; each call is seeded by its attempt number."""

    def __init__(self, world, sampler: GoalSampler, seed: int, config: SearchConfig, search: str,
                 stats: SearchStats) -> None:
        check_search(search)
        self.world, self.sampler, self.seed, self.cfg, self.search, self.stats = world, sampler, seed, config, search, stats
        self.domain = domain_of(world)
        motion.seed_planning(seed)
        self.refiner = self.domain.make_refiner(world, stats, seed, config.motion_max_checks)

    def plan(self, state, prev_label: str, attempt: int) -> tuple[list, str, float]:
        """[(option, its timed steps, its predicted end state)], why none ("" if found), plan seconds."""
        searcher = SEARCHES[self.search](self.world, self.sampler, self.refiner, self.cfg, self.stats,
                                         np.random.default_rng([self.seed, attempt]))
        t = time.perf_counter()
        found = searcher.run(state, prev_label)
        dt = time.perf_counter() - t
        self.stats.plan_time_s += dt
        if found.plan is None:
            stop = found.stop_reason
            return [], f"no plan ({'the wall-clock cap stopped the search' if stop == 'wall_clock' else stop})", dt
        out, i = [], 0
        for option in found.options:  # the timed steps of the plan, option by option
            n = len(option.steps)
            out.append((option.action, found.plan.steps[i:i + n], option.end_state))
            i += n
        return out, "", dt


def run_episode(problem: Any, sampler: GoalSampler, sampler_name: str, seed: int = 0, *,
                mode: str = "closed-loop", noise: ExecutionNoise | None = None,
                max_replans: int = DEFAULT_MAX_REPLANS, config: SearchConfig | None = None, world=None,
                search: str = "mcts") -> Episode:
    """Plan, then execute option by option with `noise` (default: the domain's expert noise), re-planning
    from the observed state when an option fails or drifts (mode "closed-loop"; "open-loop" never does)."""
    if mode not in MODES:
        raise ParameterError("mode", f"unknown mode {mode!r} (choose from {', '.join(MODES)})")
    domain = domain_of(problem)
    if domain.execute_option is None:
        raise ParameterError("mode", f"the {domain.name!r} domain cannot execute a plan option by option")
    noise = noise if noise is not None else ExecutionNoise(*domain.execution_noise)
    wall0 = time.perf_counter()
    world = world or domain.make_world(problem)
    ep = Episode(problem.name, seed, sampler_name, mode, noise, max_replans)
    planner = _Planner(world, sampler, seed, config or SearchConfig(), search, ep.stats)
    rng = np.random.default_rng([seed, 1])  # the execution noise's own stream (the search has its own)
    state, prev_label, clock = world.initial_state(), "none", 0.0
    ep.frames.append((0.0, state))
    queue, why, _ = planner.plan(state, prev_label, 0)
    ep.first_plan = tuple(str(a) for a, _, _ in queue)
    if why:
        return _end(ep, False, f"{why} from the start", wall0)
    goal = problem.goal
    limit = getattr(problem, "episode_time_limit_s", None)
    while True:
        sym = domain.symbolic_state(world, state)
        if domain.goal_reached(sym, goal):
            return _end(ep, True, "", wall0)
        if not queue:
            last = next((f" (last: {e.option} {e.verdict}: {e.why})" for e in reversed(ep.executed)
                         if e.verdict != "as planned"), "")
            return _end(ep, False, f"the plan ran to its end but the goal does not hold{last}", wall0)
        if limit is not None and clock > limit:
            return _end(ep, False, f"time out: {clock:.1f} s of execution > {limit:g} s", wall0)
        action, steps, predicted = queue.pop(0)
        index = len(ep.executed)
        offset = noise.draw(index, rng)
        out = domain.execute_option(world, state, steps, offset)
        ep.frames += [(clock + float(t), s) for t, s in out.frames if clock + float(t) > ep.frames[-1][0]]
        state, prev_label = out.state, action.labels()[-1]
        verdict, why = _compare(domain, world, predicted, state, out.reason)
        ep.executed.append(ExecutedOption(index, str(action), tuple(round(float(x), 5) for x in offset), verdict,
                                          why, round(clock, 3), round(float(out.duration_s), 3)))
        clock += float(out.duration_s)
        if verdict == "as planned" or domain.goal_reached(domain.symbolic_state(world, state), goal):
            continue
        if mode == "open-loop":
            if out.reason:  # the arm stopped (a protective stop): the blind run ends here
                return _end(ep, False, f"{action} failed: {why}", wall0)
            continue
        if len(ep.replans) >= max_replans:
            if verdict == "drifted":  # no re-plan left: carry on with the plan (drift alone is no failure)
                continue
            return _end(ep, False, f"{action} {verdict}: {why}; not recovered after {len(ep.replans)} re-plan(s) "
                                   f"(--max-replans {max_replans})", wall0)
        queue, reason, dt = planner.plan(state, prev_label, len(ep.replans) + 1)
        ep.replans.append(Replan(index, f"{action} {verdict}: {why}", round(clock, 3), not reason,
                                 tuple(str(a) for a, _, _ in queue), round(dt, 3), reason))
        if reason:
            return _end(ep, False, f"{action} {verdict}: {why}; re-plan {len(ep.replans)} found {reason}", wall0)


def _compare(domain, world, predicted, observed, stopped: str) -> tuple[str, str]:
    """(verdict, why) of an executed option against its predicted end state."""
    if stopped:
        return "failed", stopped
    want, got = domain.symbolic_state(world, predicted), domain.symbolic_state(world, observed)
    if want != got:
        return "failed", f"the symbolic state is not the planned one ({_describe(got, want)})"
    drift = domain.state_drift(world, predicted, observed) if domain.state_drift is not None else ""
    return ("drifted", drift) if drift else ("as planned", "")


def _describe(got, want) -> str:
    """The fields of two symbolic states (dataclasses) that differ, as 'field: got (planned want)'."""
    fields = getattr(got, "__dataclass_fields__", None)
    if not fields:
        return f"{got} (planned {want})"
    parts = []
    for name in fields:
        a, b = getattr(got, name), getattr(want, name)
        if a != b:
            show = (lambda v: sorted(v) if isinstance(v, frozenset) else v)  # noqa: E731
            parts.append(f"{name}: {show(a)} (planned {show(b)})")
    return "; ".join(parts)


def _end(ep: Episode, success: bool, reason: str, wall0: float) -> Episode:
    ep.success, ep.reason, ep.wall_s = success, reason, time.perf_counter() - wall0
    return ep


def episode_json(ep: Episode) -> dict:
    """The executed run as JSON: every option executed, every re-plan and why, the outcome."""
    return {"problem": ep.problem, "seed": ep.seed, "sampler": ep.sampler, "execute": ep.mode,
            "noise": {"xy": ep.noise.xy, "yaw": ep.noise.yaw, "faults": [list(f) for f in ep.noise.faults]},
            "max_replans": ep.max_replans, "success": ep.success, "reason": ep.reason,
            "first_plan": list(ep.first_plan),
            "executed": [{"index": e.index, "option": e.option, "offset": list(e.offset), "verdict": e.verdict,
                          "why": e.why, "t_start_s": e.t_start_s, "duration_s": e.duration_s} for e in ep.executed],
            "replans": [{"after_option": r.after_option, "why": r.why, "t_s": r.t_s, "solved": r.solved,
                         "options": list(r.options), "plan_time_s": r.plan_time_s, "reason": r.reason}
                        for r in ep.replans],
            "stats": ep.stats.as_dict(), "wall_s": round(ep.wall_s, 3)}


def summary(ep: Episode) -> str:
    """A human account of the executed run."""
    lines = [f"problem {ep.problem}  seed {ep.seed}  sampler {ep.sampler}  {ep.mode}  noise +-{ep.noise.xy:g} m, "
             f"+-{ep.noise.yaw:g} rad" + (f", {len(ep.noise.faults)} injected fault(s)" if ep.noise.faults else ""),
             f"plan: {', '.join(ep.first_plan) or '(none)'}"]
    replans = {r.after_option: r for r in ep.replans}
    for e in ep.executed:
        dx, dy, dyaw = e.offset
        lines.append(f"{e.index:2d}  {e.option:26s} error ({100 * dx:+.1f}, {100 * dy:+.1f}) cm {np.degrees(dyaw):+.0f} deg"
                     f"  {e.verdict}{': ' + e.why if e.why else ''}")
        if e.index in replans:
            r = replans[e.index]
            lines.append(f"    re-plan at t={r.t_s:.1f} s: " + (", ".join(r.options) if r.solved else r.reason))
    lines.append(f"{len(ep.executed)} options executed, {len(ep.replans)} re-plan(s), plan time "
                 f"{ep.stats.plan_time_s:.2f} s, wall {ep.wall_s:.1f} s")
    lines.append("SUCCESS: the goal holds in the executed world" if ep.success else f"FAILED: {ep.reason}")
    return "\n".join(lines)


def parse_noise(text: str) -> tuple[float, float]:
    """'XY,YAW' (m, rad; both >= 0) -> (xy, yaw); a UserError names the flag otherwise."""
    try:
        xy, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise UserError(f"--noise: expected XY,YAW (metres, radians), e.g. 0.018,0.18; got {text!r}") from None
    if not (np.isfinite(xy) and np.isfinite(yaw) and xy >= 0 and yaw >= 0):
        raise UserError(f"--noise: expected two finite numbers >= 0, got {text!r}")
    return xy, yaw


def add_arguments(ap) -> None:
    """The CLI flags of closed-loop execution (python -m tamp.solve)."""
    ap.add_argument("--execute", choices=MODES, default=None,
                    help="execute option by option with execution noise: closed-loop (look after each option, "
                         "re-plan when it failed or drifted) or open-loop (blind, for comparison)")
    ap.add_argument("--noise", default=None, help="execution noise XY,YAW (m, rad), uniform +- at the end of "
                    "each option's key motion (default: the domain's expert noise, stacking 0.018,0.18)")
    ap.add_argument("--max-replans", type=int, default=DEFAULT_MAX_REPLANS,
                    help=f"re-plans closed-loop may try (default {DEFAULT_MAX_REPLANS})")


def run_cli(args, problem: Any, world, sampler: GoalSampler, sampler_name: str) -> int:
    """`python -m tamp.solve --execute ...`: run the episode, print it, write --json / --html; the exit code."""
    for flag, value in (("--imagine", args.imagine), ("--meshcat", args.meshcat)):
        if value:
            raise UserError(f"{flag}: not available with --execute (use --html for the executed run)")
    if args.max_replans < 0:
        raise UserError(f"--max-replans: expected a whole number >= 0, got {args.max_replans}")
    noise = ExecutionNoise(*parse_noise(args.noise)) if args.noise is not None else None
    cfg = SearchConfig(plan_time_limit_s=args.time_limit, max_iterations=args.iterations)
    from .solver import choose_search

    search, choice = choose_search(args.search, problem)
    if choice:
        print(f"note: {choice}")
    ep = run_episode(problem, sampler, sampler_name, args.seed, mode=args.execute, noise=noise,
                     max_replans=args.max_replans, config=cfg, world=world, search=search)
    print(summary(ep))
    if args.json:
        import json

        from .fileio import write_text_atomic
        write_text_atomic(args.json, json.dumps(episode_json(ep), indent=1))
        print(f"wrote {args.json}")
    if args.html and ep.frames:
        from . import viz

        marks = [viz.Marker(r.t_s, f"re-plan {i + 1} at t={r.t_s:.1f} s: {r.why}") for i, r in enumerate(ep.replans)]
        viz.write_html(world, ep.frames, args.html, markers=marks)
        print(f"wrote {args.html}")
    return EXIT_OK if ep.success else EXIT_FAILED
