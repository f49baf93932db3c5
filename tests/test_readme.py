"""The README runs as printed: every fenced code block whose info string has the word ``runnable``.

- ```` ```bash runnable ````: the block runs with ``bash -euo pipefail`` in a fresh temporary directory
  holding a ``problems`` link to the checkout's problems (the README's commands run "from the
  checkout, where problems/ holds the shipped problems").
- ```` ```python runnable ````: the block runs as ``python -c BLOCK`` from a fresh temporary
  directory, not the checkout ("runs as printed from any directory").
- ```` ```yaml runnable file=NAME ````: the block is written to NAME in a temporary directory and
  solved there with the command the README gives for it, ``python -m tamp.solve NAME``.

Each must exit 0. Imports resolve to this checkout (PYTHONPATH), whatever the venv has installed.
The README's set-up commands (a pip install) are not runnable blocks; the test command that .ci/run
calls is checked against the README instead.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.S | re.M)
TIMEOUT_S = 240  # per block; the three blocks take ~30 s together on an idle 2-core machine


def blocks(text: str | None = None) -> list[tuple[str, dict[str, str], str]]:
    """(language, options, code) of every fenced block marked runnable, in order."""
    found = []
    for info, code in FENCE.findall(README.read_text() if text is None else text):
        words = info.split()
        if "runnable" not in words[1:]:
            continue
        options = dict(w.split("=", 1) for w in words[1:] if "=" in w)
        found.append((words[0], options, code))
    return found


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in [env.get("PYTHONPATH")] if p])
    # `python` in a block is this interpreter (the venv the tests run in)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    done = subprocess.run(args, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=TIMEOUT_S)
    assert done.returncode == 0, (f"{args[:2]}... exited {done.returncode} in {cwd}\n"
                                  f"--- stdout\n{done.stdout[-3000:]}\n--- stderr\n{done.stderr[-3000:]}")
    return done


def test_the_readme_marks_its_runnable_blocks():
    """The page keeps a shell tour, a Python snippet and a problem file that are run below."""
    langs = [lang for lang, _, _ in blocks()]
    assert "bash" in langs and "python" in langs and "yaml" in langs, langs
    for lang, options, _ in blocks():
        assert lang in ("bash", "python", "yaml"), f"no runner for a {lang!r} block"
        if lang == "yaml":
            assert "file" in options, "a runnable yaml block names its file: ```yaml runnable file=NAME"


def test_marker_parsing():
    """Only blocks marked runnable are picked, with their options; an unmarked block is not."""
    text = "```bash\nfalse\n```\n\n```bash runnable\necho hi\n```\n\n```yaml runnable file=a.yaml\nx: 1\n```\n"
    assert blocks(text) == [("bash", {}, "echo hi\n"), ("yaml", {"file": "a.yaml"}, "x: 1\n")]


def _ids(kind: str) -> list:
    return [pytest.param(code, options, id=f"{kind}-{i}")
            for i, (lang, options, code) in enumerate(b for b in blocks() if b[0] == kind)]


@pytest.mark.parametrize("code,options", _ids("bash"))
def test_shell_block_runs(code, options, tmp_path):
    (tmp_path / "problems").symlink_to(ROOT / "problems")
    _run(["bash", "-euo", "pipefail", "-c", code], tmp_path)
    for path in re.findall(r"--(?:json|html|scene-out|imagine)\s+(\S+)", code):
        assert (tmp_path / path).is_file() and (tmp_path / path).stat().st_size > 0, f"{path} not written"


@pytest.mark.parametrize("code,options", _ids("python"))
def test_python_block_runs_from_another_directory(code, options, tmp_path):
    assert not (tmp_path / "problems").exists() and tmp_path.resolve() != ROOT
    assert "assert result.success" in code  # the snippet checks its own solve, not only prints it
    _run([sys.executable, "-c", code], tmp_path)


@pytest.mark.parametrize("code,options", _ids("yaml"))
def test_problem_file_block_solves(code, options, tmp_path):
    name = options["file"]
    text = README.read_text()
    assert f"python -m tamp.solve {name}" in text, f"the README says how to solve {name}"
    (tmp_path / name).write_text(code)
    done = _run([sys.executable, "-m", "tamp.solve", name, "-q"], tmp_path)
    assert "SUCCESS" in done.stdout, done.stdout


def _readme_commands() -> list[str]:
    """The commands of the README's set-up block (comments dropped)."""
    setup = README.read_text().split("## Set-up", 1)[1]
    code = FENCE.search(setup).group(2)
    return [line.strip() for line in code.splitlines() if line.strip() and not line.lstrip().startswith("#")]


def test_ci_runs_the_readme_test_command():
    """.ci/run calls the README's test command, and the README's install names the dev extra it has."""
    install, test = _readme_commands()
    assert test == "python -m pytest -q"
    ci = [line.strip() for line in (ROOT / ".ci/run").read_text().splitlines()]
    assert test in ci, ".ci/run must run the README's test command as printed"
    assert "pip install -e '.[dev]'" in install and "python -m tamp.solve problems/stack_obstacle.yaml" in install
    assert (ROOT / "problems/stack_obstacle.yaml").is_file()
