"""Solve a problem as a library call: build the world, search options with a goal sampler, execute and verify
(`solve`), the samplers by name (`make_sampler`, `sampler_for_problem`), the plan check (`verify_plan`), the plan
JSON (`result_json`) and its human summary (`summary`). `python -m tamp.solve` (tamp/solve.py) is the command line.
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from . import motion
from .errors import ParameterError, UserError
from .diagnosis import Diagnosis, RecordingRefiner
from .registry import DEFAULT_DOMAIN, domain_of, get_domain
from .fileio import write_text_atomic
from .plan import SearchStats, SolveResult
from .protocol import GoalSampler
from .search import SEARCHES, SearchConfig, check_search

SAMPLERS = ("learned", "geometric", "heuristic", "uniform")
AUTO_SEARCH = "auto"  # the default search: chosen by the problem (choose_search)
VERIFY = ("physics", "kinematic")
DEFAULT_VERIFY = "kinematic"  # the library's check (solve, verify_plan): the fast rules, for search-heavy callers
CLI_VERIFY = "physics"  # the command lines' (tamp.solve, tamp.verify --verify): the domain's simulator decides


def make_sampler(name: str, seed: int = 0, domain: str = DEFAULT_DOMAIN, images: bool = False,
                 weights: str | Path | None = None) -> GoalSampler:
    """A sampler by name for a domain: its baselines ("geometric", "heuristic", "uniform"), or "learned", which
    loads the domain's shipped weights, or the `weights` file given (learned.LearnedGoalSampler; `images`: also
    imagine goal images)."""
    check_weights_sampler(name, weights)
    d = get_domain(domain)
    if name in d.samplers:
        return d.samplers[name](seed)
    if name == "learned":
        if d.learned is None:
            raise ParameterError("sampler", f"the {d.name!r} domain has no learned sampler "
                                 f"(choose from {', '.join(d.samplers)})")
        try:
            from learned import LearnedGoalSampler  # imports torch; tamp itself never does
        except ImportError as err:
            raise ParameterError("sampler", f"the learned sampler is not available ({err})") from None
        return LearnedGoalSampler.load(weights, domain=d.name, images=images)  # noise seed 0, as before domains existed
    raise ParameterError("sampler", f"unknown sampler {name!r} (choose from {', '.join(SAMPLERS)})")


def check_weights_sampler(name: str, weights: str | Path | None) -> None:
    """Only the learned sampler reads a weights file: a ParameterError ("weights: ...") with another."""
    if weights is not None and name != "learned":
        raise ParameterError("weights", f"only the learned sampler reads weights, not the {name} sampler")


def sampler_for_problem(name: str, problem: Any, seed: int = 0, images: bool = False,
                        weights: str | Path | None = None) -> GoalSampler:
    """`make_sampler` for this problem, checked against it (`check_sampler`). The learned sampler plans the
    options its weights were trained on, and the rule of the learned package (`learned.fallback`) says who
    proposes the rest (a place on a surface: the true-pose sampler, with a note)."""
    sampler = make_sampler(name, seed, problem.domain, images, weights)
    check_sampler(sampler, problem)
    if name == "learned":
        from learned.fallback import plan_sampler

        sampler = plan_sampler(sampler, problem, seed)
    return sampler


def check_sampler(sampler: GoalSampler, problem: Any) -> None:
    """Let a sampler refuse a problem before any planning, through its optional
    `check_problem(problem)` (the learned sampler refuses objects its weights were not trained
    on); a refusal is a UserError (one line, exit 2)."""
    check = getattr(sampler, "check_problem", None)
    if callable(check):
        check(problem)


# The shipped learned sampler is the default: it plans from the camera image and
# the robot's own state (learned/weights/MODEL_CARD.md, README's sampler benchmark).
DEFAULT_SAMPLER = "learned"


def default_sampler_name() -> str:
    """The sampler used when none is named (see DEFAULT_SAMPLER)."""
    return DEFAULT_SAMPLER


def choose_search(name: str, problem: Any) -> tuple[str, str]:
    """The search to run and why: a named one as it is (""), or for "auto" PDDL skeletons where the problem's
    domain says the task suits them (several surfaces, a restacking: `Domain.skeleton_reason`) and the pddl
    extra is installed, MCTS otherwise."""
    if name != AUTO_SEARCH:
        return name, ""
    d = domain_of(problem)
    why = d.skeleton_reason(problem) if d.skeleton_reason is not None and d.pddl_model is not None else ""
    if not why:
        return "mcts", ""
    from .pddl import planners_installed

    if planners_installed():
        return "pddl", f"--search auto chose pddl: {why}"
    return "mcts", f"--search auto chose mcts: {why} suit --search pddl, but the pddl extra is not installed"


def solve(problem: Any, sampler: GoalSampler | str | None = None, seed: int = 0, *,
          plan_time_limit_s: float = SearchConfig.plan_time_limit_s, max_iterations: int | None = None,
          config: SearchConfig | None = None, world=None, search: str = AUTO_SEARCH,
          verify: str = DEFAULT_VERIFY, images: bool = False, progress=None,
          diagnosis: Diagnosis | None = None) -> SolveResult:
    """Plan with MCTS over options (or the papers' greedy search), then execute and verify.

    Results are decided by counted budgets (`max_iterations` search iterations, each motion query
    a fixed number of validity checks), so the same seed gives the same plan under any load;
    `plan_time_limit_s` is only a wall-clock safety cap, and a search it stops says so.

    `sampler` is a GoalSampler, a name from SAMPLERS, or None for the default (DEFAULT_SAMPLER).
    Everything task-specific (world, refiner, execution check) comes from the problem's domain.

    `verify`: "kinematic" (the domain's fast execution rules, `Domain.execute`; DEFAULT_VERIFY, the default here, for
    search-heavy callers) or "physics" (then the plan also runs in `Domain.simulate` and its verdict
    decides `success`; CLI_VERIFY, the CLI's default). `result.verification` records which ran and what it found.
    `images`: a sampler built here by name also imagines goal images (--imagine).
    `progress`: an optional callable(iteration, budget, best_value, stats) the search calls each iteration
    (tamp.progress.SearchProgress prints it on stderr). `diagnosis`: the Diagnosis to count the proposals in
    (a new one if None); `result.diagnosis` is it.
    """
    if verify not in VERIFY:
        raise ParameterError("verify", f"unknown verification {verify!r} (choose from {', '.join(VERIFY)})")
    check_search(search)  # before the world is built (--search pddl without its extra: one line)
    search, choice = choose_search(search, problem)
    domain = domain_of(problem)
    name = sampler if isinstance(sampler, str) else (default_sampler_name() if sampler is None else
                                                     getattr(sampler, "name", type(sampler).__name__))
    if sampler is None or isinstance(sampler, str):
        sampler = sampler_for_problem(name, problem, seed, images=images)
    else:
        check_sampler(sampler, problem)
    motion.seed_planning(seed)
    world = world or domain.make_world(problem)
    stats = SearchStats()
    cfg = config or SearchConfig(plan_time_limit_s=plan_time_limit_s,
                                 **({} if max_iterations is None else {"max_iterations": max_iterations}))
    diagnosis = Diagnosis() if diagnosis is None else diagnosis
    refiner = RecordingRefiner(domain.make_refiner(world, stats, seed, cfg.motion_max_checks), diagnosis, stats)
    searcher = SEARCHES[search](world, sampler, refiner, cfg, stats, np.random.default_rng(seed))
    searcher.progress = progress
    state = world.initial_state()
    t = time.perf_counter()
    try:
        found = searcher.run(state)
    finally:
        if hasattr(progress, "close"):
            progress.close()
    stats.plan_time_s = time.perf_counter() - t
    plan = found.plan
    if plan is None:
        infeasible = f"{stats.infeasible_proposals} of {stats.proposals_checked} proposals infeasible"
        stop = found.stop_reason
        if stop == "exhausted":
            reason = f"no plan: every option and proposal was tried after {stats.iterations} iterations ({infeasible})"
        elif stop == "engine_error":
            reason = (f"no plan: the skeleton planner failed after {stats.iterations} iterations "
                      f"({found.engine_error}); a failure of the engine, not a proof that no plan exists")
        elif stop == "wall_clock":
            reason = (f"stopped by the wall-clock cap ({cfg.plan_time_limit_s:g} s) after {stats.iterations} of "
                      f"{cfg.max_iterations} iterations, before a plan was found ({infeasible}); where the cap ends "
                      "a search the result depends on this machine's speed and load: for one that does not, give a "
                      "smaller --iterations or a larger --time-limit")
        else:
            reason = f"no plan within {cfg.max_iterations} iterations ({infeasible})"
        if found.stop_detail:
            reason += f"; {found.stop_detail}"
        diagnosis.search = {"deepest": list(found.deepest), "never_reached": list(found.never_reached)}
        diagnosis.advice = learned_advice(sampler, problem, diagnosis)
        return SolveResult(problem.name, seed, name, False, False, None, stats, reason, search=searcher,
                           diagnosis=diagnosis, search_name=search, search_choice=choice, outcome=found)
    success, reason, frames, verification = verify_plan(problem, world, state, plan, verify)
    if not success:
        diagnosis.execution = {"kind": verification["kind"], "reason": verification["reason"]}
        diagnosis.advice = learned_advice(sampler, problem, diagnosis)
    return SolveResult(problem.name, seed, name, True, success, plan, stats, reason, frames,
                       search=searcher, verification=verification, diagnosis=diagnosis, search_name=search,
                       search_choice=choice, outcome=found)


def learned_advice(sampler: GoalSampler, problem: Any, diagnosis: Diagnosis) -> list[str]:
    """For a failed solve of a sampler that can tell (the learned one: `scene_differences`), how the scene lies
    outside its training worlds and the command to try instead; [] otherwise."""
    differ = getattr(sampler, "scene_differences", None)
    if not callable(differ):
        return []
    found = differ(problem)
    if not found:
        return []
    share = f"{diagnosis.failed} of its {diagnosis.tried} proposals were rejected; " if diagnosis.tried else ""
    lines = [f"note: {share}this scene differs from the learned model's training worlds: " + "; ".join(found)]
    lines.append("try instead: --sampler geometric (reads the true poses)")
    return lines


def _poses_json(poses: dict) -> dict:
    from .geometry import ee_pose_vector  # Drake's rotations: imported with the world, not with this module

    out = {}
    for n, X in poses.items():
        v = ee_pose_vector(np.asarray(X))
        out[n] = {"xyz": [round(float(x), 6) for x in v[:3]], "rpy": [round(float(x), 6) for x in v[3:]]}
    return out


def final_poses_key(domain) -> str:
    """The verification record's key for the objects' final poses, in the domain's words
    ("final_block_poses" for stacking, "final_object_poses" for a domain of objects)."""
    return f"final_{domain.object_noun}_poses"


def verify_plan(problem: Any, world, state, plan, verify: str = DEFAULT_VERIFY) -> tuple[bool, str, list, dict]:
    """Check a plan: the domain's kinematic rules, then (verify="physics") its simulator.

    Returns (success, reason, frames, verification) where verification is the JSON record
    {"kind", "verdict", "reason", "final_<noun>_poses", "sim_time_s"} (+ "kinematic" and "note"
    where they apply). Physics decides when it runs; a domain without `simulate` falls back to
    the kinematic check with a note.
    """
    domain = domain_of(problem)
    poses_key = final_poses_key(domain)
    kin = domain.execute(world, state, plan)
    final = getattr(kin.final_state, "object_poses", {}) if kin.final_state is not None else {}
    record = {"kind": "kinematic", "verdict": "verified" if kin.success else "failed", "reason": kin.reason,
              poses_key: _poses_json(final), "sim_time_s": None}
    if verify != "physics":
        return kin.success, kin.reason, kin.frames, record
    if domain.simulate is None:
        record["note"] = (f"the {domain.name!r} domain has no physics simulation: verified by its kinematic "
                          "rules instead")
        return kin.success, kin.reason, kin.frames, record
    phys = domain.simulate(problem, plan, state)
    physics = {"kind": "physics", "verdict": "verified" if phys.success else "failed", "reason": phys.reason,
               poses_key: _poses_json(phys.final_poses), "sim_time_s": round(float(phys.sim_time_s), 4),
               "kinematic": {"verdict": record["verdict"], "reason": kin.reason}}
    reason = phys.reason if not phys.success else ""
    if phys.success and not kin.success:
        physics["note"] = f"the kinematic rules rejected this plan ({kin.reason}); physics accepts it"
    return bool(phys.success), (f"in physics: {reason}" if reason else ""), (phys.frames or kin.frames), physics


def result_json(result: SolveResult) -> dict:
    """The plan JSON documented in the README (problem, seed, sampler, success, plan steps, stats)."""
    from .geometry import ee_pose_vector

    plan = []
    for step in result.plan.steps if result.plan else ():
        v = ee_pose_vector(step.goal)
        plan.append({
            "action": step.label,
            "option": str(step.action),
            "goal": {"xyz": [round(float(x), 6) for x in v[:3]], "rpy": [round(float(x), 6) for x in v[3:]]},
            "gripper": round(float(step.gripper), 6),
            # exact (a float's shortest repr reads back to the same float): a replay checks the very samples
            # that were planned, and accelerations recomputed from them are the planned ones
            "trajectory": {"t": [float(x) for x in step.trajectory.t],
                           "q": [[float(x) for x in q] for q in step.trajectory.q]},
        })
    return {"problem": result.problem, "seed": result.seed, "sampler": result.sampler, "solved": result.solved,
            "success": result.success, "reason": result.reason, "plan": plan, "stats": result.stats.as_dict(),
            "verification": result.verification,
            "diagnosis": result.diagnosis.as_dict() if result.diagnosis is not None else None}


def summary(result: SolveResult, verbose: bool = False) -> str:
    """A human table of the plan's steps and the outcome; a failed solve (or `verbose`) also says which
    options' proposals failed and why (tamp.diagnosis)."""
    lines = [f"problem {result.problem}  seed {result.seed}  sampler {result.sampler}"]
    if result.search_choice:
        lines.append(f"note: {result.search_choice}")
    if result.plan:
        width = max([38, *(len(s.label) for s in result.plan.steps)])  # the longest label keeps the columns aligned
        lines.append(f"{'#':>2}  {'sub-action':{width}s} {'goal xyz (m)':>26s}  {'grip':>5s}  {'time s':>6s}")
        for i, s in enumerate(result.plan.steps):
            x, y, z = s.goal[:3, 3]
            lines.append(f"{i:2d}  {s.label:{width}s} {x:8.3f} {y:8.3f} {z:8.3f}  {s.gripper:5.3f}  "
                         f"{s.trajectory.duration:6.2f}")
    st = result.stats
    lines.append(f"plan time {st.plan_time_s:.2f} s, {st.iterations} iterations of {result.search_name}, "
                 f"{st.motion_calls} motion calls ({st.motion_time_s:.2f} s), {st.ik_calls} IK calls, "
                 f"{st.sampler_calls} sampler calls")
    v = result.verification or {}
    if v.get("note"):
        lines.append(f"note: {v['note']}")
    if result.success:
        how = ("in physics (Drake simulator, %.1f s simulated)" % v["sim_time_s"] if v.get("kind") == "physics"
               else "by the kinematic rules")
        lines.append(f"SUCCESS: executed and verified {how} ({result.plan.duration:.1f} s of motion)")
    else:
        lines.append(f"FAILED: {result.reason}")
    if result.diagnosis is not None and (verbose or not result.success):
        lines += result.diagnosis.report(verbose=verbose)
    return "\n".join(lines)


def write_scene(problem: Any, path: Path) -> Path:
    """The problem's scene as an explicit problem file (Domain.scene_data), written atomically."""
    import yaml

    domain = domain_of(problem)
    if domain.scene_data is None:
        raise UserError(f"{path}: the {domain.name!r} domain cannot write its scenes as problem files")
    head = (f"# The scene of {problem.source} at seed {problem.seed}, every pose given (python -m tamp.solve "
            f"--scene-out).\n")
    return write_text_atomic(path, head + yaml.safe_dump(domain.scene_data(problem), sort_keys=False, default_flow_style=None))
