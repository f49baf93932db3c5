"""Shared command-line plumbing: user errors and failed writes become one line on stderr and exit code 2, an internal
error one line naming it and the file that holds its traceback (exit 3); the console scripts of pyproject.toml
([project.scripts]: tamp-solve, tamp-datagen, tamp-train, tamp-evaluate, tamp-verify)."""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import tempfile
import time
import traceback
from typing import Any, Callable

from .errors import ParameterError, UserError  # the errors run_main reports

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
DISTRIBUTION = "tamp-imagine"  # the installed package whose version --version reports
_prog: str | None = None  # the console script's name, as the user typed it (set by console_script)

# A library parameter's command-line flag, where the two names differ ("--" + the name otherwise)
FLAGS = {"mode": "--execute", "plan_time_limit_s": "--time-limit", "max_iterations": "--iterations"}


def flag_of(param: str) -> str:
    """The command-line flag of a library parameter: "sampler" -> "--sampler", "mode" -> "--execute"."""
    return FLAGS.get(param, "--" + param.replace("_", "-"))


def run_main(main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> None:
    """Run `main(argv)` and exit with its code; user errors and files that cannot be written
    (tamp.fileio.WriteError: a full disk, a file-size limit) print one line, no traceback (exit 2). Any other
    exception is a bug: one line naming it and the file its traceback was written to (exit 3, never the
    "no plan" code 1)."""
    from .fileio import WriteError
    from .problem import ProblemError

    try:
        code = main(argv)
    except ParameterError as err:  # a library parameter's words, as the command line's flag
        print(f"error: {flag_of(err.param)}: {' '.join(err.message.split())}", file=sys.stderr)
        code = EXIT_BAD_INPUT
    except (ProblemError, UserError, WriteError) as err:
        print(f"error: {' '.join(str(err).split())}", file=sys.stderr)  # one line, whatever the message holds
        code = EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        code = 130
    except Exception as err:  # noqa: BLE001 - a bug: reported in one line, the traceback kept in a file
        print(f"internal error: {internal_error_line(err)}", file=sys.stderr)
        code = EXIT_INTERNAL
    sys.exit(code)


def internal_error_line(err: BaseException) -> str:
    """One line for an unexpected exception: its type and message, and the file its traceback was written to
    (for a bug report); the traceback never reaches the terminal."""
    text = " ".join(f"{type(err).__name__}: {err}".split())[:300]
    try:
        fd, path = tempfile.mkstemp(prefix=f"tamp-error-{time.strftime('%Y%m%d-%H%M%S')}-", suffix=".txt")
        with os.fdopen(fd, "w") as f:
            f.write(f"{' '.join(sys.argv)}\n{package_version()}\n\n")
            f.write("".join(traceback.format_exception(err)))
        where = f"the traceback is in {path}"
    except OSError as write_err:
        where = f"its traceback could not be written ({write_err.strerror})"
    return f"{text} (a bug in {DISTRIBUTION}, not in your input; {where}: please attach it to a bug report)"


def package_version() -> str:
    """The installed tamp-imagine's version (importlib.metadata), or "unknown" in a checkout not installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return "unknown (not installed)"


def command_parser(module_prog: str, **kwargs: Any) -> argparse.ArgumentParser:
    """An ArgumentParser whose usage names the command as the user ran it (the console script's name, else
    `module_prog`, e.g. "python -m tamp.solve"), with --version."""
    ap = argparse.ArgumentParser(prog=_prog or module_prog, **kwargs)
    ap.add_argument("--version", action=VersionAction)
    return ap


class VersionAction(argparse.Action):
    """--version as argparse's own prints it ("PROG VERSION (tamp-imagine)" on stdout, exit 0), the version looked
    up only when it is asked for: importlib.metadata cost every command 30 ms of its start."""

    def __init__(self, option_strings: list[str], dest: str = argparse.SUPPRESS, default: Any = argparse.SUPPRESS,
                 help: str = "show program's version number and exit") -> None:
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser: argparse.ArgumentParser, namespace: Any, values: Any, option_string: Any = None) -> None:
        print(f"{parser.prog} {package_version()} ({DISTRIBUTION})")
        parser.exit()


def console_script(module: str) -> Callable[[], None]:
    """A console script that runs `module`'s main() as ``python -m module`` does (run_main)."""
    def script() -> None:
        global _prog
        _prog = os.path.basename(sys.argv[0]) or None
        if sys.argv[1:] == ["--version"]:  # answered before the module's imports (tamp-train's torch: seconds)
            print(f"{_prog or module} {package_version()} ({DISTRIBUTION})")
            sys.exit(EXIT_OK)
        run_main(importlib.import_module(module).main)
    script.__doc__ = f"python -m {module.removesuffix('.__main__')}"
    return script


tamp_solve = console_script("tamp.solve")
tamp_datagen = console_script("tamp.datagen.__main__")
tamp_train = console_script("learned.train")
tamp_evaluate = console_script("learned.evaluate")
tamp_verify = console_script("tamp.verify")
