"""The PDDL-focused search end to end: a seeded stacking solve through Fast Downward verifies, a
skeleton whose option cannot be refined is re-planned around, the missing extra is one line (exit 2),
and nothing of unified-planning is imported unless --search pddl asks for it."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tamp.plan import Refinement, SearchStats
from tamp.search import SearchConfig
from tamp.solver import solve, verify_plan

ROOT = Path(__file__).resolve().parents[3]
needs_pddl = pytest.mark.skipif(
    subprocess.run([sys.executable, "-c", "import unified_planning, up_fast_downward"], capture_output=True).returncode,
    reason="the PDDL extra is not installed (pip install -e '.[pddl]')")


class RejectOption:
    """A refiner that fails every proposal of one option and passes the rest to the real refiner."""

    def __init__(self, inner, option) -> None:
        self.inner, self.option, self.rejected = inner, option, 0

    def refine(self, state, action, proposal):
        if action == self.option:
            self.rejected += 1
            return Refinement(False, "rejected by the test")
        return self.inner.refine(state, action, proposal)


def focused(world, refiner_of, seed: int = 1):
    from tamp import motion
    from tamp.registry import domain_of
    from tamp.pddl.focused import FocusedSearch
    from tamp.solver import make_sampler

    motion.seed_planning(seed)
    stats, cfg = SearchStats(), SearchConfig()
    refiner = refiner_of(domain_of(world).make_refiner(world, stats, seed, cfg.motion_max_checks))
    search = FocusedSearch(world, make_sampler("geometric", seed), refiner, cfg, stats, np.random.default_rng(seed),
                           engine="fast-downward")
    return search, search.search(world.initial_state()), stats


@needs_pddl
def test_a_seeded_stacking_solve_through_fast_downward_verifies_and_repeats(stack_problem, stack_world):
    runs = [solve(stack_problem, "geometric", seed=1, world=stack_world, search="pddl") for _ in range(2)]
    for r in runs:
        assert r.success and r.verification["verdict"] == "verified", r.reason
        assert r.search.engine == "fast-downward" and len(r.search.skeletons) >= 1
        assert r.stats.motion_calls > 0 and r.stats.iterations == r.stats.proposals_checked
    a, b = (r.plan for r in runs)
    assert a.options == b.options and len(a.options) == 2
    assert all(np.allclose(x.goal, y.goal) for x, y in zip(a.steps, b.steps))


@needs_pddl
def test_an_option_no_proposal_refines_is_recorded_as_a_failed_binding_and_planned_around(stack_problem, stack_world):
    search, plan, _ = focused(stack_world, lambda inner: inner)
    assert plan is not None and search.skeletons[-1].failed_at is None
    first, tried = plan.options, len(search.skeletons)
    # the same search, but the option that completed the plan cannot be refined in any state
    search, plan, stats = focused(stack_world, lambda inner: RejectOption(inner, first[-1]))
    failed = [r for r in search.skeletons if first[-1] in r.options]
    assert failed and all(r.options[r.failed_at] == first[-1] for r in failed)
    assert search.skeletons[tried - 1].options == first  # the plan of the first search failed here ...
    assert len(search.skeletons) > tried and search.skeletons[-1].failed_at is None  # ... and was re-planned
    assert len(search.bindings) == len(search.skeletons) - 1
    assert search.refiner.rejected >= SearchConfig.k  # a round of k proposals before the binding is given up
    assert plan is not None and first[-1] not in plan.options
    ok, reason, _, _ = verify_plan(stack_problem, stack_world, stack_world.initial_state(), plan, "kinematic")
    assert ok, reason
    assert stats.infeasible_proposals >= search.refiner.rejected


@needs_pddl
def test_a_step_shared_by_several_skeletons_is_timed_once(stack_problem, stack_world):
    import dataclasses

    from tamp import motion
    from tamp.pddl.focused import FocusedSearch
    from tamp.registry import domain_of
    from tamp.solver import make_sampler

    domain = domain_of(stack_world)
    timed, runs = [], []

    def count_timed(step, world=None):
        timed.append(step)
        return domain.timed(step, world)

    def reject_first_run(world, state, plan, **kw):  # the first complete plan fails at its last step
        runs.append(plan)
        out = domain.execute(world, state, plan, **kw)
        return dataclasses.replace(out, success=False, steps_done=len(plan.steps) - 1) if len(runs) == 1 else out

    motion.seed_planning(1)
    stats, cfg = SearchStats(), SearchConfig()
    search = FocusedSearch(stack_world, make_sampler("geometric", 1),
                           domain.make_refiner(stack_world, stats, 1, cfg.motion_max_checks), cfg, stats,
                           np.random.default_rng(1), engine="fast-downward")
    search.domain = dataclasses.replace(domain, timed=count_timed, execute=reject_first_run)
    plan = search.search(stack_world.initial_state())
    assert plan is not None and len(runs) == 2 and search.execution_failures == 1
    # the second plan keeps the first option's refinement (its cache entry survives): its steps are not re-timed
    assert len(timed) == len({id(s) for s in timed}) < sum(len(p.steps) for p in runs)
    assert runs[0].steps[0] is runs[1].steps[0]


def test_without_the_extra_search_pddl_says_what_to_install_in_one_line_and_exits_2():
    code = ("import sys; sys.modules['unified_planning'] = None; from tamp.cli import run_main; "
            "from tamp.solve import main; run_main(main, ['problems/stack_obstacle.yaml', '--search', 'pddl'])")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install 'tamp-imagine[pddl]'" in lines[0] and "unified_planning" in lines[0]
    assert "Traceback" not in r.stderr


def test_nothing_of_unified_planning_is_imported_unless_the_pddl_search_is_asked_for():
    code = ("import sys, tamp.solve, tamp.search, tamp.pddl, tamp.pddl.model; from tamp.registry import get_domain; "
            "[get_domain(d) for d in ('stack', 'navigate')]; "
            "print(sorted(m for m in sys.modules if m.startswith(('unified_planning', 'up_'))))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


@needs_pddl
def test_the_cli_solves_through_pddl_with_the_same_json_verification_and_exit_codes(tmp_path, capsys):
    from tamp.solve import main
    from tests.tamp.test_solve import check_contract

    out = tmp_path / "plan.json"
    assert main(["problems/navigate.yaml", "--search", "pddl", "--sampler", "geometric", "--seed", "3",
                 "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    check_contract(doc, n_joints=3)  # the base's (x, y, yaw)
    assert doc["success"] and doc["verification"]["verdict"] == "verified" and doc["verification"]["kind"] == "physics"
    assert main(["problems/stack_obstacle.yaml", "--search", "pddl", "--sampler", "geometric", "--iterations", "1"]) == 1
    printed = capsys.readouterr().out
    assert "no plan within 1 iterations" in printed and "skeletons from fast-downward" in printed


@needs_pddl
def test_a_domain_without_a_pddl_model_refuses_the_pddl_search_in_one_line():
    from tamp.cli import UserError
    from tamp.problem import problem_from_dict
    from tests.test_toy_domain import PROBLEM

    with pytest.raises(UserError, match=r"^search: pddl: the 'tests.toy_domain' domain has no PDDL model"):
        solve(problem_from_dict(PROBLEM, seed=0), "geometric", seed=0, search="pddl")


@needs_pddl
def test_a_skeleton_planner_that_keeps_failing_ends_the_solve_naming_its_failure(stack_problem, stack_world, monkeypatch):
    """An engine crash (seen once under load) is not a proof that no plan exists: the reason says what failed."""
    from types import SimpleNamespace

    from unified_planning.engines import PlanGenerationResultStatus

    from tamp.pddl.planner import SkeletonPlanner

    crash = SimpleNamespace(status=PlanGenerationResultStatus.MEMOUT, plan=None,
                            log_messages=[SimpleNamespace(message="Memory limit has been reached.\n")])
    monkeypatch.setattr(SkeletonPlanner, "_fast_downward", lambda self, p, timeout_s: crash)
    result = solve(stack_problem, "geometric", seed=1, world=stack_world, search="pddl")
    assert not result.success
    assert result.reason.startswith("no plan: the skeleton planner failed after 0 iterations "
                                    "(fast-downward ended with MEMOUT twice: Memory limit has been reached.)")
    assert "every option and proposal was tried" not in result.reason
