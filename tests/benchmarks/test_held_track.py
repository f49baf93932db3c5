"""benchmarks/held_track.py: how far a carried block strays in physics from the plan."""
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))  # as when it runs as a script: its sibling solve.py
spec = importlib.util.spec_from_file_location("held_track", ROOT / "benchmarks" / "held_track.py")
ht = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ht)


def test_the_default_plans_carried_block_stays_within_millimetres_of_the_plan(capsys):
    row = ht.measure(str(ROOT / "problems" / "stack_obstacle.yaml"), 0, "mcts")
    assert row is not None and row["verdict"][0], row and row["verdict"]
    transfer = row["steps"]["place(on=green):align_with_stack"]
    total, tracking, pivot, force, _ = transfer
    assert 0 < tracking < 0.001 and 0 <= pivot < 0.005 and total <= tracking + pivot + 1e-9 and force < 2
    assert ht.main([str(ROOT / "problems" / "stack_obstacle.yaml"), "--search", "mcts"]) == 0
    out = capsys.readouterr().out
    assert "physics passed" in out and "align_with_stack" in out
