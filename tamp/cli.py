"""Shared command-line plumbing: user errors become one line on stderr and exit code 2."""
from __future__ import annotations

import sys
from typing import Callable

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class UserError(Exception):
    """Bad input a user can fix (a file, a flag, a dataset): reported in one line, exit 2."""


def run_main(main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> None:
    """Run `main(argv)` and exit with its code; user errors print one line, no traceback."""
    from .problem import ProblemError

    try:
        code = main(argv)
    except (ProblemError, UserError) as err:
        print(f"error: {' '.join(str(err).split())}", file=sys.stderr)  # one line, whatever the message holds
        code = EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        code = 130
    sys.exit(code)
