"""benchmarks/ab.py: a folder that is not a checkout of this repository is one clear line and exit 2."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_a_folder_that_is_not_a_checkout_is_one_line_and_exit_2(tmp_path):
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "ab.py"), "--old", str(tmp_path), "--new",
                          str(ROOT), "problems/stack_obstacle.yaml"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 2
    assert out.stderr.strip() == f"error: {tmp_path}: not a checkout of this repository (no tamp/__init__.py)"
