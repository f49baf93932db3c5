"""Tests of tamp.cli: user errors are one line on stderr and exit code 2; a bug one line and exit code 3."""
import pytest

import re
from pathlib import Path

from tamp.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERNAL, UserError, run_main


def test_a_user_error_is_one_line_even_when_its_message_is_not(capsys):
    def main(argv):
        raise UserError("weights.pt: not a checkpoint (UnpicklingError: Weights only load failed.\n\nCheck the docs\n)")

    with pytest.raises(SystemExit) as info:
        run_main(main, [])
    assert info.value.code == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err == "error: weights.pt: not a checkpoint (UnpicklingError: Weights only load failed. Check the docs )\n"


def test_an_internal_error_is_one_line_its_own_exit_code_and_a_file_with_its_traceback(capsys, tmp_path, monkeypatch):
    """A bug (here a KeyError deep in a call) never prints a traceback and never exits 1, the code of "no plan":
    one line names it and the file that holds the traceback for a bug report."""
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)  # re-read TMPDIR

    def deep():
        return {}["table"]

    def main(argv):
        return deep()

    with pytest.raises(SystemExit) as info:
        run_main(main, [])
    assert info.value.code == EXIT_INTERNAL and EXIT_INTERNAL not in (0, EXIT_FAILED, EXIT_BAD_INPUT)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("internal error: KeyError: 'table'")
    path = Path(re.search(r"the traceback is in (\S+):", err).group(1))
    assert path.parent == tmp_path
    text = path.read_text()
    assert "Traceback (most recent call last)" in text and "in deep" in text and "KeyError: 'table'" in text


def run_script(script: str, *args: str):
    """Run a console script of tamp.cli as its installed launcher does (sys.argv[0] is the script's path)."""
    import subprocess
    import sys

    code = f"import sys; sys.argv = ['/venv/bin/{script}', *sys.argv[1:]]; import tamp.cli; tamp.cli.{script.replace('-', '_')}()"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("script", ["tamp-solve", "tamp-verify", "tamp-datagen", "tamp-train", "tamp-evaluate"])
def test_every_console_script_has_version_and_names_itself_in_its_usage(script):
    from importlib.metadata import version

    r = run_script(script, "--version")
    assert r.returncode == 0 and r.stdout == f"{script} {version('tamp-imagine')} (tamp-imagine)\n", r.stderr
    r = run_script(script, "--help")
    assert r.returncode == 0 and r.stdout.startswith(f"usage: {script} "), r.stdout[:200]


def test_python_m_keeps_its_module_name_in_the_usage():
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "tamp.solve", "--bogus"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.startswith("usage: python -m tamp.solve ")


def test_tamp_train_version_answers_without_importing_torch():
    """--version is answered before the module's imports: tamp-train's torch took 4.7 s to print a version."""
    import subprocess
    import sys

    code = ("import sys; sys.argv = ['/venv/bin/tamp-train', '--version']; import tamp.cli\n"
            "try:\n    tamp.cli.tamp_train()\nexcept SystemExit:\n    pass\n"
            "print('torch' in sys.modules, 'learned.train' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.startswith("tamp-train ") and r.stdout.endswith("False False\n"), r.stdout


def test_a_library_call_names_its_parameter_and_the_command_line_its_flag(capsys):
    """solve(sampler="nope") says "sampler: ..." (a library user never sees a flag); the command line says the same
    under its flag, and a parameter whose flag differs (mode: --execute) is mapped."""
    from tamp.closed_loop import run_episode
    from tamp.errors import ParameterError
    from tamp.problem import load_problem
    from tamp.solver import check_weights_sampler, make_sampler, solve

    problem = load_problem("explicit_scene")
    calls = [lambda: solve(problem, sampler="nope"), lambda: solve(problem, "geometric", verify="maybe"),
             lambda: solve(problem, "geometric", search="astar"), lambda: make_sampler("nope"),
             lambda: check_weights_sampler("geometric", "w.pt"),
             lambda: run_episode(problem, make_sampler("geometric"), "geometric", mode="sideways")]
    for call, param in zip(calls, ("sampler", "verify", "search", "sampler", "weights", "mode")):
        with pytest.raises(ParameterError) as info:
            call()
        assert info.value.param == param and str(info.value).startswith(f"{param}: ") and "--" not in str(info.value)

    def main(argv):
        raise ParameterError("mode", "unknown mode 'sideways' (choose from closed-loop, open-loop)")

    with pytest.raises(SystemExit):
        run_main(main, [])
    assert capsys.readouterr().err == "error: --execute: unknown mode 'sideways' (choose from closed-loop, open-loop)\n"
