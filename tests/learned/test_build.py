"""learned.build: a recipe's datasets, training and export as one resumable command."""
import sys

import pytest

from learned.build import main, stage_commands
from learned.recipes import load_recipe, load_recipe_data
from tamp.cli import UserError


def test_the_shipped_recipe_names_its_datasets_and_training_ignores_them():
    data = load_recipe_data("stack_prompted_hue")
    assert [d["problem"] for d in data] == ["problems/stack_obstacle.yaml", "problems/stack_random.yaml"]
    assert data[1]["expert"] == ["goal_bias=0.8"] and data[0]["out"] == "stack_obstacle"
    assert "data" not in load_recipe("stack_prompted_hue")


def test_the_build_runs_datagen_per_dataset_then_training_then_export(tmp_path):
    cmds = stage_commands("stack_prompted_hue", tmp_path / "d", tmp_path / "r", workers=1, threads=2)
    modules = [c[2] for c in cmds]
    assert modules == ["tamp.datagen", "tamp.datagen", "learned.train", "learned.export"]
    assert cmds[1][cmds[1].index("--expert") + 1] == "goal_bias=0.8"
    train = cmds[2]
    assert train[3:5] == [str(tmp_path / "d/stack_obstacle"), str(tmp_path / "d/stack_random")]
    assert train[train.index("--out") + 1] == str(tmp_path / "r/stack_prompted_hue")
    assert cmds[3][-1] == str(tmp_path / "r/stack_prompted_hue/model.pt")
    assert all(c[0] == sys.executable for c in cmds)


def test_a_recipe_without_datasets_or_with_a_bad_entry_is_refused_in_one_line(tmp_path):
    bare = tmp_path / "bare.yaml"
    bare.write_text("config: fast\nsteps: 10\n")
    with pytest.raises(UserError, match="names no datasets"):
        stage_commands(str(bare), tmp_path, tmp_path, None, None)
    bad = tmp_path / "bad.yaml"
    bad.write_text("data:\n  - problem: p.yaml\n    trials: 0\n")
    with pytest.raises(UserError, match=r"data\[0\]\.trials: expected a whole number >= 1") as err:
        load_recipe_data(str(bad))
    assert "\n" not in str(err.value)


def test_a_dry_run_prints_the_commands_and_runs_nothing(tmp_path, capsys):
    assert main(["stack_prompted", "--dry-run", "--workers", "2", "--data-root", str(tmp_path / "d"), "--runs", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    commands = [line for line in out if line.startswith("$ ")]
    assert len(commands) == 4 and commands[0].startswith("$ python -m tamp.datagen problems/stack_obstacle.yaml --trials 6000")
    assert not (tmp_path / "d").exists()
    # each stage with its estimate from the measured rates: 6,000 trials on 2 workers at 1.7 trials/s each
    assert out[1] == "  (about 29 min on a 2-core CPU; a stage resumes where it stopped)"
    assert out[-1].startswith("total: about ") and out[-1].split()[2] != "0.0"
