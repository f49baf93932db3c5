"""Tests of tamp.schema: the strict YAML reader's bounds, describe's bounds, spot lists."""
from __future__ import annotations

from pathlib import Path

import pytest

from tamp import schema, yaml_read
from tamp.schema import Where, describe, expect_spots
from tamp.yaml_read import ProblemError, read_yaml


def one_line_error(path: Path) -> ProblemError:
    with pytest.raises(ProblemError) as info:
        read_yaml(path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(f"{path}: ") and ": -:" not in text
    return info.value


def billion_laughs(levels: int = 9) -> str:
    """The classic alias bomb: 9 aliases of 9 aliases of ... ('lol' 9**levels times when expanded)."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_an_alias_bomb_is_refused_before_anything_expands_it(tmp_path):
    path = tmp_path / "laughs.yaml"
    path.write_text(billion_laughs())
    err = one_line_error(path)
    assert "too large" in err.message and "aliases" in err.message


def test_a_document_that_contains_itself_is_refused(tmp_path):
    path = tmp_path / "loop.yaml"
    path.write_text("robot: &r {start_q: *r}\n")
    assert "recursive" in one_line_error(path).message


def test_aliases_that_expand_to_little_still_read(tmp_path):
    path = tmp_path / "ok.yaml"
    path.write_text("a: &q [0.3, -1.33]\nb: *q\nc: {<<: {x: 1}, y: 2}\n")
    assert read_yaml(path) == {"a": [0.3, -1.33], "b": [0.3, -1.33], "c": {"x": 1, "y": 2}}


def test_a_file_over_the_size_limit_is_refused_unread(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("# " + "x" * (yaml_read.MAX_FILE_BYTES - 3) + "\n")  # exactly at the limit: read
    assert read_yaml(path) is None
    spots = "spots: [" + ", ".join(f"[{i * 1e-4:.4f}, 0.1]" for i in range(600_000)) + "]\n"  # ~10 MB
    path.write_text(spots)
    err = one_line_error(path)
    assert "too large" in err.message and "1 MB" in err.message


def test_an_unreadable_value_is_one_line(tmp_path):
    path = tmp_path / "digits.yaml"
    path.write_text("seed: " + "9" * 5000 + "\n")  # Python refuses ints of over 4300 digits
    assert "invalid YAML" in one_line_error(path).message


def test_describe_never_renders_more_than_its_limit():
    loop: list = []
    loop.append(loop)  # a structure that contains itself
    for value in (loop, "x" * 10_000_000, 10 ** 5000, {"k" * 500: 1}, list(range(10 ** 6))):
        for limit in (10, 60):
            text = describe(value, limit)
            assert len(text) <= limit and "\n" not in text
    assert describe([1, [2, [3]]]) == "[1, [2, [3]]]"
    assert describe(list(range(100)), 20) == "[0, 1, 2, 3, 4, 5..."
    assert describe({"a": 1, "b": [2]}) == "a mapping {'a': ..., 'b': ...}"


def test_spots_listed_twice_are_named_with_both_places():
    with pytest.raises(ProblemError, match=r"spot \[-0.46, 0.0\] is listed twice \(items 0 and 2\)"):
        expect_spots([[-0.46, 0.0], [-0.4, 0.0], [-0.46, 0.0]], Where("p.yaml", "spots"))
    many = [[i * 1e-3, 0.0] for i in range(schema.MAX_SPOTS - 1)] + [[0.005, 0.0]]  # a long list: a set finds it
    with pytest.raises(ProblemError, match=rf"listed twice \(items 5 and {schema.MAX_SPOTS - 1}\)"):
        expect_spots(many, Where("p.yaml", "spots"))


def test_the_number_of_spots_is_capped_before_they_are_checked(monkeypatch):
    where = Where("p.yaml", "blocks.spots")
    real_cap = schema.MAX_SPOTS
    monkeypatch.setattr(schema, "MAX_SPOTS", 10)
    assert len(expect_spots({"x": [0.1, 0.2], "y": [0.1, 0.2, 0.3, 0.4, 0.5]}, where)) == 10
    with pytest.raises(ProblemError, match="too many spots: a grid of 4 x 3 .at most 10 spots."):
        expect_spots({"x": [0.1, 0.2, 0.3, 0.4], "y": [0.1, 0.2, 0.3]}, where)
    with pytest.raises(ProblemError, match="too many spots: 11"):
        expect_spots([[i, 0.0] for i in range(11)], where)
    monkeypatch.setattr(schema, "MAX_SPOTS", real_cap)
    with pytest.raises(ProblemError, match=rf"too many spots: 200000 \(at most {real_cap}\)"):
        expect_spots([[0.0, 0.0]] * 200_000, where)


def test_a_whole_file_error_names_the_file_and_the_reason_with_no_placeholder_field(tmp_path):
    """The CLI's line for an error about the whole file: "error: FILE: REASON", no "-:" where a field would be."""
    import subprocess
    import sys

    path = tmp_path / "big.yaml"
    path.write_text("#" * (yaml_read.MAX_FILE_BYTES + 10) + "\n")
    r = subprocess.run([sys.executable, "-m", "tamp.solve", str(path)], capture_output=True, text=True, timeout=120,
                       cwd=Path(__file__).resolve().parents[2])
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.strip() == (f"error: {path}: file is too large (over 1 MB, {yaml_read.MAX_FILE_BYTES} bytes, "
                                "the limit for a problem file)")
