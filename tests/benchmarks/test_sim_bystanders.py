"""benchmarks/sim_bystanders.py: a plan simulated with every block free and with its bystanders welded."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("sim_bystanders", ROOT / "benchmarks" / "sim_bystanders.py")
sb = importlib.util.module_from_spec(spec)
spec.loader.exec_module(sb)


def test_the_default_scene_is_verified_alike_with_and_without_welded_bystanders(capsys):
    row = sb.measure(str(ROOT / "problems" / "stack_obstacle.yaml"), 0, 1)
    assert row is not None and row["free"][0] and row["weld"][0]
    assert 0 <= row["welded"] <= row["blocks"] - 2 and row["free_s"] > 0 and row["welded_s"] > 0
    assert sb.main([str(ROOT / "problems" / "stack_obstacle.yaml")]) == 0
    assert "same: free True, welded True" in capsys.readouterr().out
