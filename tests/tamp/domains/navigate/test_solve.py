"""End to end in the navigation domain: the shared search, solve and CLI plan and verify a drive."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from tamp.domains.navigate.task import at_object
from tamp.problem import load_problem
from tamp.solver import solve

ROOT = Path(__file__).resolve().parents[4]
FILE = ROOT / "problems" / "navigate.yaml"


def test_solve_plans_executes_and_verifies_a_drive_to_the_goal_object(nav_problem):
    r = solve(nav_problem, "geometric", seed=0, plan_time_limit_s=10)
    assert r.success, r.reason
    assert [str(a) for a in r.plan.options][-1] == "investigate(barrel)"
    end = r.frames[-1][1]
    assert at_object(nav_problem, end.q) == "barrel"


def test_same_seed_same_plan():
    p = load_problem(FILE, seed=3)
    a, b = solve(p, "geometric", seed=3, plan_time_limit_s=10), solve(p, "geometric", seed=3, plan_time_limit_s=10)
    assert a.success and b.success
    wa = np.concatenate([s.waypoints for s in a.plan.steps])
    wb = np.concatenate([s.waypoints for s in b.plan.steps])
    assert wa.shape == wb.shape and np.allclose(wa, wb)


def test_the_uniform_baseline_proposes_no_standoff_and_fails_cleanly():
    r = solve(load_problem(FILE, seed=0), "uniform", seed=0, plan_time_limit_s=3)
    assert not r.solved and "infeasible" in r.reason


def test_the_cli_solves_the_shipped_problem_and_writes_json_and_html(tmp_path):
    out, html = tmp_path / "plan.json", tmp_path / "plan.html"
    r = subprocess.run([sys.executable, "-m", "tamp.solve", str(FILE), "--seed", "2", "--json", str(out),
                        "--html", str(html)], cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "SUCCESS" in r.stdout and "investigate(barrel):drive" in r.stdout
    doc = json.loads(out.read_text())
    assert doc["success"] and doc["problem"] == "navigate" and doc["sampler"] == "learned"
    step = doc["plan"][-1]
    assert step["action"] == "investigate(barrel):drive" and len(step["goal"]["xyz"]) == 3
    assert all(len(row) == 3 for row in step["trajectory"]["q"]) and len(step["trajectory"]["t"]) >= 2
    assert html.stat().st_size > 100_000 and html.read_text().rstrip().endswith("</html>")
