"""tamp.parallel: tasks as Ray tasks on a local instance, every result back once."""
import pytest

from tamp.parallel import ray_results


@pytest.fixture(scope="module")
def local_ray():
    import ray

    yield
    ray.shutdown()


def test_every_tasks_result_comes_back_once(local_ray):
    assert sorted(ray_results(lambda a, b: a ** b, [(2, 3), (3, 2), (2, 5)])) == [8, 9, 32]


def test_a_missing_ray_is_a_one_line_error(monkeypatch):
    import sys

    from tamp.errors import UserError

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(UserError, match="Ray is not installed"):
        list(ray_results(pow, [(2, 3)]))
