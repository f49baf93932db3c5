"""The domain registry and the claim that the shared code has no domain special cases."""
import re
from pathlib import Path

import pytest

from tamp.domains import Domain, domain_of, get_domain, known_domains
from tamp.problem import ProblemError, load_problem, problem_from_dict

ROOT = Path(__file__).resolve().parents[3]
SHARED = ["tamp/search.py", "tamp/solve.py", "tamp/datagen/run.py", "tamp/datagen/__main__.py", "tamp/viz.py",
          "tamp/problem.py", "learned/sampler.py", "learned/pose.py", "learned/data.py", "learned/train.py"]


def test_both_domains_are_registered_and_complete():
    assert set(known_domains()) >= {"stack", "navigate"}
    for name in ("stack", "navigate"):
        d = get_domain(name)
        assert isinstance(d, Domain) and d.name == name
        assert {"geometric", "uniform"} <= set(d.samplers)
        assert d.make_expert is not None and d.learned is not None
        assert d.learned.weights.endswith("model.pt")


def test_unknown_domain_is_a_key_error_naming_the_known_ones():
    with pytest.raises(KeyError, match="known: stack, navigate"):
        get_domain("kitchen")


def test_problem_files_choose_their_domain():
    assert domain_of(load_problem(ROOT / "problems/stack_obstacle.yaml")).name == "stack"
    assert domain_of(load_problem(ROOT / "problems/navigate.yaml")).name == "navigate"


def test_an_unknown_domain_in_a_file_is_one_line_naming_the_field():
    with pytest.raises(ProblemError) as err:
        problem_from_dict({"domain": "kitchen", "goal": {}}, "x.yaml")
    assert str(err.value) == "x.yaml: domain: unknown domain 'kitchen' (known: stack, navigate)"


@pytest.mark.parametrize("path", SHARED)
def test_shared_code_never_branches_on_a_domain_name(path):
    """No `== "stack"`, no import of a domain's task modules: the shared code asks the Domain."""
    text = (ROOT / path).read_text()
    assert not re.search(r"""==\s*["'](stack|navigate)["']""", text), path
    assert not re.search(r"from (tamp|\.+)\.?(options|physics|skills|execute|domains\.navigate)\b", text), path
    assert not re.search(r"from (tamp|\.+) import .*\b(options|physics|skills)\b", text), path
