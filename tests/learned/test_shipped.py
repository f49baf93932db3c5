"""Shipped weights by name (learned.shipped): --weights NAME and LearnedGoalSampler.load(NAME), a file
that exists winning over a name, and an unknown name's one-line error listing the shipped ones."""
import subprocess
import sys
from pathlib import Path

import pytest

from learned import LearnedGoalSampler
from learned.shipped import WEIGHTS_DIR, prompted_for, resolve_weights, shipped_names
from tamp.cli import UserError

ROOT = Path(__file__).resolve().parents[2]


def test_the_shipped_weights_have_names():
    assert shipped_names() == ("default", "navigate", "stack", "stack_broad", "stack_hue", "stack_prompted")
    assert resolve_weights("stack_prompted") == WEIGHTS_DIR / "stack_prompted" / "model.pt"
    assert resolve_weights("navigate.pt") == WEIGHTS_DIR / "navigate" / "model.pt"
    assert resolve_weights("stack") == WEIGHTS_DIR / "model.pt"  # the grid model, by name
    # the stacking default is the colour-agnostic stack_hue (since 2026-12-25)
    assert resolve_weights("default") == resolve_weights(None) == WEIGHTS_DIR / "stack_hue" / "model.pt"
    assert resolve_weights("default", domain="navigate") == WEIGHTS_DIR / "navigate" / "model.pt"


def test_a_file_that_exists_wins_over_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "stack_prompted").write_bytes(b"mine")
    assert resolve_weights("stack_prompted") == Path("stack_prompted")


def test_an_unknown_name_lists_the_shipped_ones():
    with pytest.raises(UserError) as info:
        resolve_weights("stack_promted")
    assert str(info.value) == ("stack_promted: weights file not found (shipped weights: default, navigate, stack, "
                               "stack_broad, stack_hue, stack_prompted; or train one: see learned/weights/MODEL_CARD.md)")


def test_load_takes_a_shipped_name():
    sampler = LearnedGoalSampler.load("stack_prompted")
    assert sampler.prompts is not None and Path(sampler.source) == WEIGHTS_DIR / "stack_prompted" / "model.pt"
    assert LearnedGoalSampler.load("navigate", domain="navigate").domain == "navigate"
    with pytest.raises(UserError, match="of the 'navigate' domain"):
        LearnedGoalSampler.load("navigate")  # the stacking domain's sampler, given navigation weights


def test_the_prompted_model_of_a_domain_is_known():
    assert prompted_for("stack") == ("stack_broad", "stack_hue", "stack_prompted") and prompted_for("navigate") == ()


def test_solve_names_shipped_weights_in_its_help_and_its_error():
    def solve(*args):
        return subprocess.run([sys.executable, "-m", "tamp.solve", *args], cwd=ROOT, capture_output=True,
                              text=True, timeout=120)

    assert "default, navigate, stack, stack_broad, stack_hue, stack_prompted" in " ".join(solve("--help").stdout.split())
    r = solve("stack_obstacle", "--weights", "stack_promted")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert r.stderr.startswith("error: stack_promted: weights file not found (shipped weights: default, navigate")
