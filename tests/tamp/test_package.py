"""The package's names: `tamp.solve` is only ever the command-line module (the library call is tamp.solver.solve)."""
import subprocess
import sys
import types


def test_tamp_solve_is_the_command_line_module_never_the_function():
    # a fresh interpreter: before `import tamp.solve` the name is absent, after it is the module
    code = ("import tamp\n"
            "try:\n    tamp.solve\nexcept AttributeError:\n    print('absent')\n"
            "import tamp.solve, types\n"
            "print(isinstance(tamp.solve, types.ModuleType), hasattr(tamp.solve, 'main'))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split("\n")[:2] == ["absent", "True True"]


def test_the_library_solve_lives_in_tamp_solver():
    import tamp
    import tamp.solve
    import tamp.solver

    assert isinstance(tamp.solve, types.ModuleType) and callable(tamp.solver.solve)
    assert "solve" not in tamp.__all__


def test_the_world_of_a_problem_is_make_world_not_a_class_lookalike():
    import tamp

    assert callable(tamp.make_world) and "make_world" in tamp.__all__
    assert not hasattr(tamp, "World") and "World" not in tamp.__all__
