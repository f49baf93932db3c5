"""benchmarks/place_errors.py: the learned sampler's places onto a block against the true target, one tower3 world."""
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))  # as when it runs as a script: its sibling proposals.py and solve.py
spec = importlib.util.spec_from_file_location("place_errors", ROOT / "benchmarks" / "place_errors.py")
pe = importlib.util.module_from_spec(spec)
spec.loader.exec_module(pe)


def test_each_place_onto_a_block_is_measured_at_its_level_against_its_target(capsys):
    from learned.sampler import LearnedGoalSampler
    from tamp.problem import load_problem

    problem = load_problem(str(ROOT / "problems" / "tower3.yaml"), seed=100001)
    rows = pe.place_errors(problem, LearnedGoalSampler.load("stack_hue"), 100001, top=2)
    assert sorted({r["level"] for r in rows}) == [1, 2]  # a three-block tower: onto the base, then onto the middle
    assert [r["rank"] for r in rows] == [0, 1, 0, 1]
    assert all(r["dxy"] >= 0 and abs(r["dz"]) < 0.3 for r in rows)
    assert pe.main(["--seeds", "100001:100002", "--top", "2"]) == 0
    out = capsys.readouterr().out
    assert "2 (top-ranked)" in out and "1 (ranks 2-2)" in out
