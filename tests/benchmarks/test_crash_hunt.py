"""A sample of benchmarks/crash_hunt.py: generated user scenes through the command line end in exit 0, 1 or 2,
never in an internal error (3). The sample holds the combinations that crashed once: --execute with --search
pddl (the closed loop read the MCTS tree off a PDDL searcher), the heuristic sampler under PDDL (its prior
needs the truth), and scenes whose goal holds at the start (the summary of an empty plan raised TypeError)."""
import importlib.util
from pathlib import Path

import pytest
import yaml

from tamp.cli import EXIT_INTERNAL
from tamp.domains.stack.scene_generator import user_scene

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "crash_hunt.py"
spec = importlib.util.spec_from_file_location("crash_hunt", SCRIPT)
hunt = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hunt)

SAMPLE = [(10, "learned", "pddl", "open-loop"), (14, "geometric", "auto", "closed-loop"),
          (33, "heuristic", "pddl", None), (16, "geometric", "mcts", "open-loop"), (5, "uniform", "greedy", None),
          (7, "learned", "mcts", "closed-loop"), (9, "learned", "pddl", None), (36, "uniform", "auto", None)]


@pytest.mark.parametrize("seed,sampler,search,execute", SAMPLE)
def test_a_generated_scene_never_ends_in_an_internal_error(tmp_path, seed, sampler, search, execute):
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(user_scene(seed, "train" if seed % 2 == 0 else "test"), sort_keys=False))
    argv = [str(path), "--sampler", sampler, "--search", search, "--verify", "kinematic", "-q", "--iterations", "6"]
    code, line = hunt.run(argv + (["--execute", execute] if execute else []))
    assert code != EXIT_INTERNAL, line
    assert code in (0, 1, 2)


def test_the_hunt_runs_every_combination_of_sampler_search_and_execute_mode(tmp_path):
    runs = hunt.cases(48, 4, tmp_path)
    scenes = [argv for name, argv in runs if name.startswith("scene")]
    combos = {(a[a.index("--sampler") + 1], a[a.index("--search") + 1],
               a[a.index("--execute") + 1] if "--execute" in a else None) for a in scenes}
    assert combos == set(hunt.COMBINATIONS) and len(scenes) == 48
    assert all((tmp_path / f"scene_{i}.yaml").is_file() for i in range(48))
