"""benchmarks/blocksworld.py's pure parts: walking the user's folder (their data_generation tree, one set's
folder, a missing or empty one: one line) and building the table beside the published one."""
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "blocksworld.py"
spec = importlib.util.spec_from_file_location("blocksworld_benchmark", SCRIPT)
bw = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bw)


def touch(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("objects: {}\n")
    return path


def test_walks_their_tree_one_split_per_set(tmp_path):
    for name in ("stacking", "clutter"):
        for split in ("train", "test"):
            for i in (2, 1):
                touch(tmp_path / name / split / f"{split}_{i}.yaml")
    (tmp_path / "generate_problems.py").write_text("")
    touch(tmp_path / "test_problem.yaml")  # a loose file beside the sets (theirs has one)
    (tmp_path / "empty_set").mkdir()
    sets = bw.problem_sets(tmp_path)
    assert list(sets) == ["clutter", "stacking"]
    assert [p.name for p in sets["stacking"]] == ["test_1.yaml", "test_2.yaml"]
    assert [p.name for p in bw.problem_sets(tmp_path, "train")["clutter"]] == ["train_1.yaml", "train_2.yaml"]


def test_one_sets_folder_is_named_after_the_set(tmp_path):
    touch(tmp_path / "non_monotonic" / "test" / "a.yaml")
    touch(tmp_path / "mine" / "b.yaml")
    assert list(bw.problem_sets(tmp_path / "non_monotonic" / "test")) == ["non_monotonic"]
    assert list(bw.problem_sets(tmp_path / "mine")) == ["mine"]
    assert list(bw.problem_sets(tmp_path / "non_monotonic")) == ["non_monotonic"]  # a set's folder: its split


@pytest.mark.parametrize("make, words", [
    (lambda p: p / "nowhere", "no such folder"),
    (lambda p: (p / "empty").mkdir() or p / "empty", "no problem files"),
    (lambda p: touch(p / "file.yaml"), "not a folder"),
])
def test_a_missing_or_empty_folder_is_one_clear_line(tmp_path, make, words):
    folder = make(tmp_path)
    with pytest.raises(bw.BenchmarkError, match=words):
        bw.problem_sets(folder)
    r = subprocess.run([sys.executable, str(SCRIPT), "--problems", str(folder)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0 and words in r.stderr
    assert r.stderr.startswith(f"error: --problems {folder}: ") and "Traceback" not in r.stderr


def row(file, solved, time_s=None, calls=None, height=2, unreachable=(), error="", name="stacking"):
    return {"set": name, "sampler": "geometric", "search": "mcts", "file": file, "solved": solved, "time_s": time_s,
            "motion_calls": calls, "goal_stack": height, "unreachable": list(unreachable), "error": error}


def test_summaries_count_unreachable_and_unloaded_apart():
    rows = [row("a", True, 2.0, 10, 1), row("b", True, 4.0, 30, 2), row("c", False, 90.0, 200, 2),
            row("d", True, 1.0, 5, 3, unreachable=[("block5", "too far")]),
            row("e", False, error="e.yaml: blocks: bad"),
            row("f", False, name="clutter")]
    s, c = bw.summarize(rows)
    assert (s["set"], s["n"], s["solved"]) == ("stacking", 3, 2)
    assert s["mean_time_s"] == pytest.approx(3.0) and s["median_time_s"] == pytest.approx(3.0)
    assert s["median_motion_calls"] == 20
    assert s["by_goal_stack"] == {1: (1, 1), 2: (1, 2)}
    assert s["unreachable"] == ["d"] and s["unreachable_solved"] == 1
    assert s["not_loaded"] == [("e", "e.yaml: blocks: bad")]
    assert (c["set"], c["n"], c["solved"], c["mean_time_s"], c["median_motion_calls"]) == ("clutter", 1, 0, None, None)


def test_the_table_sits_beside_the_published_one():
    rows = [row("a", True, 2.0, 10, 1), row("d", False, unreachable=[("block5", "too far")]),
            row("x", True, 5.0, 7, 1, name="sorting")]
    text = bw.format_table(bw.summarize(rows), 90)
    lines = text.splitlines()
    ours = lines.index("| stacking | ours: geometric + mcts | 1/1 | 2.00 | 2.00 | 10 | 1: 1/1 |")
    assert lines[ours + 1:ours + 4] == ["| stacking | theirs: ADAPTIVE | 47/100 | 16.95 | - | - | - |",
                                        "| stacking | theirs: INFORMED | 54/100 | 7.94 | - | - | - |",
                                        "| stacking | theirs: PLOI | 47/100 | 9.20 | - | - | - |"]
    assert not any("sorting | theirs" in line for line in lines)  # they published no sorting row
    assert "other hardware" in text and "order of magnitude" in text
    assert "stacking (geometric + mcts): 1 with an object the arm cannot reach, not counted (solved anyway: 0): d" in text
    assert bw.PUBLISHED["distractors"]["PLOI"] == (100, 6.62) and bw.PUBLISHED["non_monotonic"]["INFORMED"] == (58, 33.88)


def test_a_limited_run_spans_the_set_from_its_first_to_its_last_file():
    names = [f"{i:03d}" for i in range(100)]
    picked = bw.evenly_spaced(names, 5)
    assert picked == ["000", "025", "050", "074", "099"]
    assert bw.evenly_spaced(names[:3], 5) == names[:3] and bw.evenly_spaced(names, 1) == ["000"]


@pytest.mark.parametrize("plan_time, solved", [(89.0, True), (94.2, False)])
def test_a_plan_found_past_the_time_limit_counts_as_unsolved(monkeypatch, plan_time, solved):
    """The search checks its clock between refinements, so a verified plan may come after the limit: it is
    not counted (their counts are of problems solved within 90 s)."""
    from types import SimpleNamespace

    import tamp.solver

    result = SimpleNamespace(success=True, reason="", plan=[], stats=SimpleNamespace(plan_time_s=plan_time, motion_calls=9))
    monkeypatch.setattr(tamp.solver, "solve", lambda *a, **k: result)
    checked = []
    monkeypatch.setattr(tamp.solver, "verify_plan", lambda *a: checked.append(a[-1]) or (True, "", [], {}))
    row = bw.run_one(ROOT / "problems" / "blocksworld_example.yaml", "mine", "geometric", "pddl", 90.0, 0)
    assert row["solved"] is solved and row["time_s"] == plan_time
    assert ("past the 90 s limit" in row["reason"]) is not solved
    assert checked == (["physics"] if solved else [])  # a late plan is not run in physics


def test_the_run_order_spreads_over_sets_and_sizes():
    names = [f"{i:02d}" for i in range(10)]
    order = bw.spread(names)
    assert sorted(order) == names and order[:3] == ["00", "09", "04"]  # ends, then the middle
    pairs = bw.interleave({"a": names[:3], "b": names[:1]})
    assert pairs == [("a", "00"), ("b", "00"), ("a", "02"), ("a", "01")]


def fake_runs(monkeypatch) -> list[str]:
    """Replace run_one with a fake that solves every problem at once: the list of the files it was given."""
    ran = []

    def fake(path, set_name, sampler, search, time_limit, seed, robot=None):
        ran.append(path.name)
        return {**row(path.name, True, 1.0, 3, name=set_name), "seed": seed, "time_limit_s": time_limit}

    monkeypatch.setattr(bw, "run_one", fake)
    return ran


def test_a_run_resumes_from_its_rows_file(tmp_path, monkeypatch):
    """Each row is appended as it is done; a second run with the same file plans only the rest, and a last
    line cut off by a kill is planned again."""
    for name in ("p1", "p2", "p3"):
        touch(tmp_path / "set" / "test" / f"{name}.yaml")
    ran = fake_runs(monkeypatch)
    rows_file = tmp_path / "rows.jsonl"
    argv = ["--problems", str(tmp_path / "set"), "--rows", str(rows_file), "--limit", "2"]
    assert bw.main(argv) == 0 and ran == ["p1.yaml", "p3.yaml"]
    rows_file.write_text(rows_file.read_text() + '{"set": "set", "fi')  # killed mid-line
    ran.clear()
    assert bw.main(argv[:-2]) == 0 and ran == ["p2.yaml"]
    assert len(bw.read_rows(rows_file)) == 3
    ran.clear()
    assert bw.main(argv + ["--report"]) == 0 and ran == []  # the table of what is there, nothing planned
    with pytest.raises(bw.BenchmarkError, match="--report: give the --rows file"):
        bw.main(["--problems", str(tmp_path / "set"), "--report"])
    rows_file.write_text('not json\n' + rows_file.read_text())
    with pytest.raises(bw.BenchmarkError, match="line 1 is not a row"):
        bw.read_rows(rows_file)


def test_a_report_counts_each_row_by_the_current_import_rule(tmp_path, monkeypatch, capsys):
    """A row planned before the import rule named a block out of reach is counted apart in a later report."""
    from tests.tamp.domains.stack.test_drake_tamp import STACKED

    far = STACKED.replace("X_WO: [0.55, 0.05, 0.325, 0.0, 0.0, 6.5]", "X_WO: [0.79, 0.36, 0.325, 0.0, 0.0, 6.5]")
    far = far.replace("X_WO: [0.55, 0.05, 0.371, 0.0, 0.0, 0.3]", "X_WO: [0.79, 0.36, 0.371, 0.0, 0.0, 0.3]")
    (tmp_path / "set" / "test").mkdir(parents=True)
    (tmp_path / "set" / "test" / "far.yaml").write_text(far)
    touch(tmp_path / "set" / "test" / "near.yaml")  # not theirs: its row stays as it was
    fake_runs(monkeypatch)  # rows with nothing out of reach, as an older rule wrote them
    argv = ["--problems", str(tmp_path / "set"), "--rows", str(tmp_path / "rows.jsonl"),
            "--json", str(tmp_path / "o.json")]
    assert bw.main(argv) == 0
    assert bw.main(argv + ["--report"]) == 0
    out = json.loads((tmp_path / "o.json").read_text())
    (summary,) = out["summaries"]
    assert summary["unreachable"] == ["far.yaml"] and summary["n"] == 1 and summary["unreachable_solved"] == 1
    assert all(not r["unreachable"] for r in bw.read_rows(tmp_path / "rows.jsonl"))  # the file is not rewritten


def test_a_partial_run_says_how_much_of_the_set_it_ran():
    s = bw.summarize([row("a", True, 2.0, 10, 1)])[0]
    s["in_set"] = 100
    assert "| 1/1 (1 of 100 run) |" in bw.format_table([s], 90)


def test_shards_split_the_run_and_together_plan_every_problem_once(tmp_path, monkeypatch):
    """--shard K/N takes the K-th of every N problems by run order, whatever is already done, so two shards
    on one rows file (or a shard resumed after the other finished) plan each problem exactly once."""
    for name in ("p1", "p2", "p3", "p4", "p5"):
        touch(tmp_path / "set" / "test" / f"{name}.yaml")
    ran = fake_runs(monkeypatch)
    rows_file = tmp_path / "rows.jsonl"
    argv = ["--problems", str(tmp_path / "set"), "--rows", str(rows_file)]
    assert bw.main(argv + ["--shard", "2/2"]) == 0
    second = list(ran)
    ran.clear()
    assert bw.main(argv + ["--shard", "1/2"]) == 0
    assert len(second) == 2 and len(ran) == 3 and not set(second) & set(ran)
    ran.clear()
    assert bw.main(argv + ["--shard", "2/2"]) == 0 and ran == []  # resumed: its share is done
    assert sorted(r["file"] for r in bw.read_rows(rows_file)) == [f"p{i}.yaml" for i in range(1, 6)]


@pytest.mark.parametrize("text", ["0/2", "3/2", "1-2", "a/b"])
def test_a_bad_shard_is_argparses_one_line_error(text, capsys):
    with pytest.raises(SystemExit) as exit_info:
        bw.parse_args(["--problems", "x", "--shard", text])
    assert exit_info.value.code == 2 and "--shard" in capsys.readouterr().err


def test_a_report_counts_each_failure_by_its_latest_rerun_and_keeps_what_solved(tmp_path, capsys):
    def job(file, solved, time_s):
        return {**row(file, solved, time_s, 10, name="set"), "seed": 0, "time_limit_s": 90.0}

    for name in ("p1", "p2", "p3"):
        touch(tmp_path / "set" / "test" / f"{name}.yaml")
    write = lambda path, rows: path.write_text("".join(json.dumps(r) + "\n" for r in rows))  # noqa: E731
    write(tmp_path / "rows.jsonl", [job("p1.yaml", True, 5.0), job("p2.yaml", False, 90.0), job("p3.yaml", False, 90.0)])
    write(tmp_path / "old.jsonl", [job("p1.yaml", False, 90.0), job("p2.yaml", True, 40.0), job("p3.yaml", True, 30.0)])
    write(tmp_path / "new.jsonl", [job("p3.yaml", False, 90.0)])  # p3's latest second try failed
    argv = ["--problems", str(tmp_path / "set"), "--rows", str(tmp_path / "rows.jsonl"), "--report",
            "--json", str(tmp_path / "o.json")]
    assert bw.main(argv + ["--rerun", str(tmp_path / "old.jsonl"), "--rerun", str(tmp_path / "new.jsonl")]) == 0
    assert "2 unsolved rows counted by their re-run" in capsys.readouterr().out
    rows = json.loads((tmp_path / "o.json").read_text())["rows"]
    assert sorted((r["file"], r["solved"], r["time_s"]) for r in rows) == [
        ("p1.yaml", True, 5.0), ("p2.yaml", True, 40.0), ("p3.yaml", False, 90.0)]
    with pytest.raises(bw.BenchmarkError, match="--rerun .*missing.jsonl: no such file"):
        bw.main(argv + ["--rerun", str(tmp_path / "missing.jsonl")])
    with pytest.raises(bw.BenchmarkError, match="--rerun: only with --report"):
        bw.main(argv[:4] + ["--rerun", str(tmp_path / "old.jsonl")])


def test_ray_tasks_plan_the_rows_one_process_plans(tmp_path):
    """--ray (a local Ray instance) plans each problem as a task: the same rows as the run in one process."""
    import ray

    from tests.tamp.domains.stack.test_drake_tamp import STACKED

    (tmp_path / "set" / "test").mkdir(parents=True)
    (tmp_path / "set" / "test" / "a.yaml").write_text(STACKED)
    (tmp_path / "set" / "test" / "b.yaml").write_text("objects: [not, a, world]\n")  # a file that fails to load
    base = ["--problems", str(tmp_path / "set"), "--search", "pddl", "--time-limit", "900"]  # solved long before
    assert bw.main(base + ["--rows", str(tmp_path / "one.jsonl")]) == 0
    try:
        assert bw.main(base + ["--rows", str(tmp_path / "ray.jsonl"), "--ray"]) == 0
    finally:
        ray.shutdown()

    def comparable(path):
        return sorted((json.dumps({k: v for k, v in r.items() if k != "time_s"}, sort_keys=True)
                       for r in bw.read_rows(path)))

    one = comparable(tmp_path / "one.jsonl")
    assert len(one) == 2 and any('"solved": true' in r for r in one)
    assert comparable(tmp_path / "ray.jsonl") == one
