"""Tests of tamp.cli: user errors are one line on stderr and exit code 2."""
import pytest

from tamp.cli import EXIT_BAD_INPUT, UserError, run_main


def test_a_user_error_is_one_line_even_when_its_message_is_not(capsys):
    def main(argv):
        raise UserError("weights.pt: not a checkpoint (UnpicklingError: Weights only load failed.\n\nCheck the docs\n)")

    with pytest.raises(SystemExit) as info:
        run_main(main, [])
    assert info.value.code == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err == "error: weights.pt: not a checkpoint (UnpicklingError: Weights only load failed. Check the docs )\n"
