"""benchmarks/camera_coverage.py: which of a drake-tamp world's objects the learned model's camera sees, and what
one camera over all four tables would give."""
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "camera_coverage.py"
sys.path.insert(0, str(SCRIPT.parent))
spec = importlib.util.spec_from_file_location("camera_coverage_benchmark", SCRIPT)
bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench)


def test_objects_on_the_tables_beside_the_robot_are_out_of_its_view_and_one_in_front_is_in(tmp_path, capsys):
    from tests.tamp.domains.stack.test_drake_tamp import STACKED

    folder = tmp_path / "stacking" / "test"
    folder.mkdir(parents=True)
    (folder / "a.yaml").write_text(STACKED)  # its four objects stand on the +x and -y tables
    moved = STACKED.replace("X_WO: [0.05, -0.55, 0.325, 0.0, 0.0, 0.0]", "X_WO: [-0.5, 0.0, 0.325, 0.0, 0.0, 0.0]")
    (folder / "b.yaml").write_text(moved.replace("on-table: [purple_table, base_link]", "on-table: [blue_table, base_link]"))
    assert bench.main(["--problems", str(tmp_path / "stacking")]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("| stacking |"))
    cells = row.strip("| ").split(" | ")
    assert cells[1:4] == ["2", "8", "1 (12.5%)"]
    assert 3.0 < float(cells[4]) < 8.0  # a block in front spans a few pixels of the 64
    assert cells[5:] == ["1.60", "1.8"]  # the tables reach 0.8 m from the base: 1.6 m at 64 px
    assert "all sets: 1 of 8 object centres inside the image (12.5%)" in out


def test_a_missing_folder_is_one_line_and_exit_2(tmp_path, capsys):
    assert bench.main(["--problems", str(tmp_path / "none")]) == 2
    assert capsys.readouterr().err.startswith("error: --problems")
