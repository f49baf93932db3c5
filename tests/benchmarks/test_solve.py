"""benchmarks/solve.py: a problem file it cannot read is one line and exit 2, before any worker starts."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_a_missing_problem_file_is_one_line_naming_it(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "solve.py"), "--problem", "problems/nope.yaml",
                        "--seeds", "0:1"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: problems/nope.yaml: no such file"), r.stderr
    assert "Traceback" not in r.stderr
