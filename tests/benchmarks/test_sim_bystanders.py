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


FAR_APART = """
name: far_apart
robot: {start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]}
blocks:
  - {name: red, position: [-0.46, 0.12]}
  - {name: blue, position: [-0.46, 0.0]}
  - {name: green, position: [-0.30, -0.25]}
  - {name: yellow, position: [-0.58, -0.25]}
goal: {on: [red, blue]}
"""


def test_blocks_far_from_the_plan_are_welded_and_the_verdict_is_the_same(tmp_path):
    """red onto blue: green and yellow stand far from both and from every tool goal, so both are welded (a
    benchmark that welded nothing would pass the test above)."""
    path = tmp_path / "far.yaml"
    path.write_text(FAR_APART)
    row = sb.measure(str(path), 0, 1)
    assert row is not None and row["free"][0] and row["weld"][0]
    assert row["blocks"] == 4 and row["welded"] == 2
