"""benchmarks/startup.py prints each run's median wall time."""
import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "startup.py"
spec = importlib.util.spec_from_file_location("startup", SCRIPT)
startup = importlib.util.module_from_spec(spec)
spec.loader.exec_module(startup)


def test_one_repeat_prints_the_three_timings(capsys):
    assert startup.main(["--repeats", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split(" median")[0].strip() for line in lines] == ["solve, physics check", "solve, kinematic check",
                                                                   "import tamp.solve"]
    assert all(float(line.split("median")[1].split()[0]) > 0 for line in lines)
