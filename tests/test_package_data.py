"""The shipped files are package data, found through importlib.resources (as from the wheel, which
.ci/wheel_check.sh builds and runs): the Drake models, the weights with their model cards, the problem
files, and a problem loads by name."""
import json
import subprocess
import sys
import tomllib
from fnmatch import fnmatch
from importlib import import_module
from importlib.resources import files
from pathlib import Path

import pytest

from tamp.registry import get_domain, known_domains
from tamp.problem import ProblemError, load_problem, problem_file, shipped_problems

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ("blocksworld_example", "explicit_scene", "navigate", "stack_broad", "stack_obstacle", "stack_panda",
            "stack_random", "tower3")


def test_the_drake_models_are_package_data():
    from tamp.resources import MODELS

    models = files("tamp") / "models"
    assert MODELS == models
    for name in ("ur5_gripper.urdf", "block.sdf", "table.sdf", "obstacle.sdf", "ground.sdf", "husky.sdf",
                 "nav_cone.sdf", "nav_cylinder.sdf", "surface.sdf", "box_block.sdf"):
        assert (models / name).is_file(), name
    assert "package://" not in (models / "ur5_gripper.urdf").read_text()  # primitives only: nothing to resolve
    panda = models / "panda"
    assert (panda / "panda.urdf").is_file() and (panda / "LICENSE").is_file() and (panda / "meshes" / "hand.obj").is_file()
    assert "package://" not in (panda / "panda.urdf").read_text()  # its meshes beside it: nothing to download


def test_the_weights_and_model_cards_are_package_data():
    from learned.shipped import WEIGHTS, domain_weights

    weights = files("learned") / "weights"
    assert WEIGHTS == weights / "model.pt"
    for folder in (weights, weights / "navigate"):
        for name in ("model.pt", "config.json", "MODEL_CARD.md", "eval.json", "eval.md"):
            assert (folder / name).is_file(), folder / name
    for name in ("model.pt", "config.json", "MODEL_CARD.md", "eval_random.json", "eval_obstacle.json",
                 "model.encoder.onnx", "model.imagine.onnx", "model.prior.onnx"):
        assert (weights / "stack_prompted" / name).is_file(), name  # the colour-agnostic stacking model
    for name in known_domains():
        path = domain_weights(name)
        assert path.is_file() and path == files("learned") / get_domain(name).learned.weights


def test_the_problems_are_package_data_and_load_by_name():
    folder = files("tamp") / "problems"
    assert shipped_problems() == PROBLEMS
    assert all((folder / f"{n}.yaml").is_file() for n in PROBLEMS)
    assert problem_file("stack_obstacle") == problem_file("stack_obstacle.yaml") == folder / "stack_obstacle.yaml"
    by_name, by_path = load_problem("stack_obstacle", seed=3), load_problem(folder / "stack_obstacle.yaml", seed=3)
    assert by_name.name == by_path.name == "stack_obstacle" and by_name.source == by_path.source
    assert [b.name for b in by_name.blocks] == [b.name for b in by_path.blocks]
    assert load_problem("navigate").domain == "navigate"


def test_a_file_that_exists_wins_over_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("tower3").write_text("blocks: [1, 2\n")  # not the shipped tower3: its error names this file
    with pytest.raises(ProblemError, match=r"^tower3: invalid YAML"):
        load_problem("tower3")
    assert problem_file("tower3") == "tower3"
    assert problem_file("tower3.yaml") == files("tamp") / "problems/tower3.yaml"


@pytest.mark.parametrize("given,hint", [("stack_obstacl", "did you mean stack_obstacle? "),
                                        ("nowhere/stack_obstacle.yaml", "did you mean stack_obstacle? "),
                                        ("tower_3", "did you mean tower3? "), ("nope", "")])
def test_an_unknown_name_lists_the_shipped_ones_and_the_nearest(given, hint):
    with pytest.raises(ProblemError) as info:
        load_problem(given)
    assert str(info.value) == f"{given}: no such file ({hint}shipped problems: {', '.join(PROBLEMS)})"


def test_the_checkout_problems_folder_is_the_shipped_one():
    """The repo-root problems/ (the README's problems/NAME.yaml) links to tamp/problems/: one place."""
    root = ROOT / "problems"
    assert root.is_symlink() and root.resolve() == (ROOT / "tamp/problems").resolve()


def test_pyproject_ships_every_tracked_data_file():
    """Each file git tracks in tamp/ and learned/ is a module or matches the package-data globs."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    globs = config["package-data"]
    tracked = subprocess.run(["git", "ls-files", "tamp", "learned"], cwd=ROOT, capture_output=True, text=True)
    if tracked.returncode or not tracked.stdout:
        pytest.skip("not a git checkout")
    for rel in tracked.stdout.split():
        if rel.endswith(".py"):
            continue
        package, _, inner = rel.partition("/")
        assert any(fnmatch(inner, g) and inner.count("/") == g.count("/") for g in globs.get(package, [])), rel


def test_every_console_script_runs_a_main_through_run_main():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert set(scripts) == {"tamp-solve", "tamp-datagen", "tamp-train", "tamp-evaluate", "tamp-verify"}
    for target in scripts.values():
        module, _, attr = target.partition(":")
        assert callable(getattr(import_module(module), attr)), target
    for module in ("tamp.solve", "tamp.datagen.__main__", "learned.train", "learned.evaluate"):
        assert callable(import_module(module).main), module


def test_a_console_script_exits_2_on_a_bad_problem_name():
    code = "import sys; from tamp.cli import tamp_solve; sys.argv = ['tamp-solve', 'nope']; tamp_solve()"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip() == f"error: nope: no such file (shipped problems: {', '.join(PROBLEMS)})"


def test_datagen_takes_a_problem_name(tmp_path):
    from learned.data import dataset_camera
    from tamp.datagen.__main__ import main
    from tamp.datagen.store import open_dataset

    assert main(["stack_obstacle", "--trials", "1", "--out", str(tmp_path / "ds"), "--workers", "1"]) == 0
    manifest = json.loads((tmp_path / "ds/manifest.json").read_text())
    assert Path(manifest["problem"]) == files("tamp") / "problems/stack_obstacle.yaml"  # a file, for the camera
    assert dataset_camera(open_dataset(tmp_path / "ds")) == load_problem("stack_obstacle").camera


def test_browser_tests_skipped_for_want_of_chromium_say_so_in_one_summary_line(tmp_path):
    """tests/conftest.py's summary: N browser tests without chromium -> one line naming what to install,
    while any other skip keeps its own -ra line."""
    (tmp_path / "test_pages.py").write_text(
        "import pytest\n"
        "@pytest.mark.parametrize('page', range(3))\n"
        "def test_page(page):\n"
        "    pytest.skip('chromium is not installed (apt-get install chromium): cannot screenshot')\n"
        "def test_other():\n"
        "    pytest.skip('something else')\n")
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-ra", "-p", "tests.conftest", str(tmp_path)],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    lines = r.stdout.splitlines()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "3 browser tests skipped: apt-get install chromium to run them" in lines, r.stdout
    assert not [l for l in lines if "SKIPPED" in l and "chromium" in l], r.stdout  # not one line each
    assert [l for l in lines if "SKIPPED" in l and "something else" in l], r.stdout
    assert "1 skipped, 3 skipped (no chromium)" in lines[-1], lines[-1]
