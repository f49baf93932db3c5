"""benchmarks/skeleton_search.py: each Fast Downward configuration plans a shipped problem's first skeleton, and
a missing file is one line (exit 2)."""
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("up_fast_downward", reason="the PDDL extra is not installed (pip install -e '.[pddl]')")

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "skeleton_search.py"
spec = importlib.util.spec_from_file_location("skeleton_search_benchmark", SCRIPT)
bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench)


def test_every_configuration_plans_the_shortest_skeleton_of_a_small_problem(capsys):
    assert bench.main([str(ROOT / "problems" / "tower3.yaml"), "--timeout", "30"]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("| tower3.yaml |"))
    assert [cell.split(", ")[1] for cell in row.strip("| ").split(" | ")[2:]] == ["4", "4", "4"]
    for name in ("optimal A* h^max", "weighted A* FF", "greedy FF"):
        assert f"{name}: solved 1 of 1" in out


def test_a_missing_problem_file_is_one_line_and_exit_2(tmp_path):
    out = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / "none.yaml")], capture_output=True, text=True)
    assert out.returncode == 2 and out.stderr.strip().startswith("error: ") and len(out.stderr.strip().splitlines()) == 1
    assert "none.yaml" in out.stderr
