"""The layout's promises: the shared core (tamp outside tamp/domains/<name>/, and learned) imports no
domain module, only the registry (tamp.registry) names domains, no module imports from an enclosing
package's __init__ (an import "running back up"), and no import loop exists, whether its imports sit at
module level or inside functions."""
import ast
import re
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("tamp", "learned")


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path, module_level_only: bool = False) -> set[str]:
    """The absolute module names `path` imports (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    package = module_name(path) if path.name == "__init__.py" else module_name(path).rpartition(".")[0]
    nodes = tree.body if module_level_only else list(ast.walk(tree))
    found = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[:len(parts) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names}
    return found


def python_files():
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


DOMAIN_PACKAGES = sorted(f"tamp.domains.{d.name}" for d in (ROOT / "tamp/domains").iterdir()
                         if (d / "__init__.py").is_file())


def is_domain_module(name: str) -> bool:
    return any(name == d or name.startswith(d + ".") for d in DOMAIN_PACKAGES)


REGISTRY_MODULES = ("tamp.registry",)  # the registry: it names the domain packages
SHARED = [p for p in python_files() if not is_domain_module(module_name(p)) and module_name(p) not in REGISTRY_MODULES]


def test_the_shared_code_list_covers_the_core_and_learned():
    names = {module_name(p) for p in SHARED}
    assert {"tamp.search", "tamp.solve", "tamp.arm.planner", "tamp.datagen.run", "tamp.viz",
            "learned.sampler", "learned.data", "learned.metrics", "learned.train"} <= names


@pytest.mark.parametrize("path", SHARED, ids=lambda p: str(p.relative_to(ROOT)))
def test_shared_code_imports_no_domain_module(path):
    """Anywhere in the file, lazily or not: the shared code asks the Domain record instead."""
    bad = sorted(m for m in imports(path) if is_domain_module(m))
    assert not bad, f"{path.relative_to(ROOT)} imports {bad}"
    text = path.read_text()
    assert not re.search(r"""==\s*["'](stack|navigate)["']""", text), "branches on a domain name"
    named = [d for d in DOMAIN_PACKAGES if d in text]
    assert not named, f"names the domain module(s) {named}"


def test_the_registry_names_every_domain_package():
    from tamp.registry import REGISTRY

    assert sorted(REGISTRY.values()) == DOMAIN_PACKAGES


def test_domains_do_not_import_each_other():
    for path in python_files():
        name = module_name(path)
        if not is_domain_module(name):
            continue
        own = ".".join(name.split(".")[:3])
        other = sorted(m for m in imports(path) if is_domain_module(m) and not m.startswith(own))
        assert not other, f"{name} imports {other}"


def upward_imports(path: Path) -> list[str]:
    """`from PKG import NAME` where PKG encloses the importing module and NAME is not one of PKG's modules:
    a name taken from an enclosing package's __init__."""
    src = module_name(path)
    package = src if path.name == "__init__.py" else src.rpartition(".")[0]
    tree = ast.parse(path.read_text())
    names = {module_name(p) for p in python_files()}
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom):
            continue
        base = node.module or ""
        if node.level:
            parts = package.split(".")
            parts = parts[:len(parts) - node.level + 1]
            base = ".".join(parts + ([node.module] if node.module else []))
        if base and (src.startswith(base + ".")) and base != src:
            found += [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" not in names]
    return found


@pytest.mark.parametrize("path", python_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_import_runs_back_up_into_an_enclosing_package(path):
    bad = upward_imports(path)
    assert not bad, f"{path.relative_to(ROOT)} takes {bad} from an enclosing package's __init__"


def test_no_import_loop_at_any_depth():
    """Lazy imports inside functions count too: a loop deferred into a function body is still a loop."""
    graph = nx.DiGraph()
    names = {module_name(p) for p in python_files()}
    for path in python_files():
        src = module_name(path)
        for target in imports(path):
            while target and target not in names:  # `from pkg import name` where name is not a module
                target = target.rpartition(".")[0]
            if target and target != src and not src.startswith(target + "."):
                graph.add_edge(src, target)
    cycles = list(nx.simple_cycles(graph))
    assert not cycles, f"import loops: {cycles[:3]}"


# The modules that are command lines (their errors name flags); every other module is library code, whose errors
# name a call's parameters (tamp.errors.ParameterError) and never a flag.
COMMAND_LINE_MODULES = {"tamp.solve", "tamp.verify", "tamp.cli", "tamp.datagen.__main__", "tamp.datagen.run",
                        "tamp.closed_loop", "learned.train_config", "learned.recipes", "learned.train",
                        "learned.evaluate", "learned.build", "learned.export", "learned.calibrate"}
FLAG_ERROR = re.compile(r"""raise\s+(UserError|ParameterError)\(\s*f?["']--""")


@pytest.mark.parametrize("path", [p for p in python_files() if module_name(p) not in COMMAND_LINE_MODULES],
                         ids=lambda p: module_name(p))
def test_library_errors_name_no_command_line_flag(path):
    assert not FLAG_ERROR.search(path.read_text()), f"{module_name(path)} raises an error worded as a flag"


def test_the_flag_check_finds_a_flag_worded_error():
    assert FLAG_ERROR.search('raise UserError(f"--sampler: unknown")') and not FLAG_ERROR.search('raise UserError("x")')


def private_attributes(path: Path) -> list[str]:
    """`x._name` in `path` where x is not `self` or `cls`: a reach into another object's private attribute
    (dunders aside)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
                and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))):
            found.append(ast.unparse(node))
    return found


# The reaches into private attributes that stay, each for its reason.
PRIVATE_REACHES = {
    "tamp/datagen/run.py": {"os._exit"},  # the standard library's documented exit without cleanup
    "tamp/pddl/planner.py": {"super()._base_cmd"},  # the override of unified-planning's hook extends its base
    "tamp/progress.py": {"self.bar._time"},  # tqdm's clock, set so that the bar counts from the search's start
    "tamp/domains/stack/world.py": {"state._cache"},  # a WorldState's memo (tamp/state.py): still to be made public
    # the simulator's per-step contact monitor, wrapped to watch a held block: tamp/domains/stack/sim.py is to
    # give it a public hook
    "benchmarks/held_track.py": {"sim._Run"},
}


@pytest.mark.parametrize("path", python_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_class_reaches_into_another_objects_private_attributes(path):
    """A class uses another's public methods (GreedySearch builds its nodes with its MCTS's make_node, expand,
    node_obs and truth), never its underscore names."""
    allowed = PRIVATE_REACHES.get(str(path.relative_to(ROOT)), set())
    bad = sorted(set(private_attributes(path)) - allowed)
    assert not bad, f"{path.relative_to(ROOT)} reaches into {bad}"


def test_greedy_search_calls_no_underscore_method_of_its_mcts():
    tree = ast.parse((ROOT / "tamp/search.py").read_text())
    greedy = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "GreedySearch")
    reaches = [ast.unparse(n) for n in ast.walk(greedy) if isinstance(n, ast.Attribute) and n.attr.startswith("_")
               and not (isinstance(n.value, ast.Name) and n.value.id == "self")]
    assert not reaches, reaches
    assert private_attributes(ROOT / "tamp/search.py") == []


def test_the_private_reach_check_finds_one():
    assert private_attributes(ROOT / "tamp/progress.py") == ["self.bar._time"]


BENCHMARKS = sorted((ROOT / "benchmarks").glob("*.py"))


def private_imports(path: Path) -> list[str]:
    """The underscore names `path` imports from tamp or learned (`from tamp.x import _y`, `import tamp._x`)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in PACKAGES:
            found += [f"{node.module}.{a.name}" for a in node.names if a.name.startswith("_")]
            found += [node.module] if any(p.startswith("_") for p in node.module.split(".")) else []
        elif isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] in PACKAGES
                      and any(p.startswith("_") and p != "__init__" for p in a.name.split("."))]
    return found


def edits_sys_path(path: Path) -> bool:
    return any(isinstance(n, ast.Attribute) and n.attr == "path" and isinstance(n.value, ast.Name) and n.value.id == "sys"
               for n in ast.walk(ast.parse(path.read_text())))


@pytest.mark.parametrize("path", BENCHMARKS, ids=lambda p: str(p.relative_to(ROOT)))
def test_a_benchmark_uses_only_public_names_and_leaves_sys_path_alone(path):
    """A benchmark reads what tamp and learned document (tamp.plan.SearchOutcome, a Diagnosis's records, ...), and
    its sibling scripts from its own folder, which Python puts on sys.path when it runs as a script."""
    rel = str(path.relative_to(ROOT))
    assert not private_imports(path), f"{rel} imports {private_imports(path)}"
    bad = sorted(set(private_attributes(path)) - PRIVATE_REACHES.get(rel, set()))
    assert not bad, f"{rel} reaches into {bad}"
    assert not edits_sys_path(path), f"{rel} edits sys.path"


def test_the_benchmark_checks_find_what_they_forbid(tmp_path):
    bench = tmp_path / "b.py"
    bench.write_text("import sys\nfrom tamp.search import _Node\nimport tamp._x\nsys.path.insert(0, '.')\n"
                     "from tamp import registry\nregistry._loaded.clear()\n")
    assert private_imports(bench) == ["tamp.search._Node", "tamp._x"]
    assert edits_sys_path(bench) and private_attributes(bench) == ["registry._loaded"]


@pytest.mark.parametrize("path", python_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_imports_another_modules_underscore_name(path):
    """What one module takes from another is that module's public name (tamp.verify imported solver's
    _poses_json, unused)."""
    taken = [f"{n.module}.{a.name}" for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.ImportFrom)
             for a in n.names if a.name.startswith("_") and not a.name.startswith("__")]
    assert not taken, f"{path.relative_to(ROOT)} imports {taken}"
