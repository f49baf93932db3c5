"""The errors a user can fix: `UserError` (bad input: a file, a value, a dataset) and `ParameterError` (a bad
value of a library call's parameter, named as the call names it). The command line reports either in one line
(`tamp.cli.run_main`), a ParameterError under its flag's name: `solve(problem, sampler="x")` says
"sampler: unknown sampler 'x' ...", `tamp-solve --sampler x` says "--sampler: unknown sampler 'x' ..."."""
from __future__ import annotations


class UserError(Exception):
    """Bad input a user can fix (a file, a flag, a dataset): reported in one line, exit 2."""


class ParameterError(UserError):
    """A bad value of the library parameter `param` ("sampler", "weights", "search", "verify", "mode"): its
    text is "param: message"; the command line prints it as "--flag: message" (`tamp.cli.FLAGS`)."""

    def __init__(self, param: str, message: str) -> None:
        self.param, self.message = param, message
        super().__init__(f"{param}: {message}")
