"""tamp.attempt: a failed solve's recordings show what it attempted (the deepest refined path of its search tree)
and say that it failed; the imagine grid keeps each row's labels in that row's band."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tamp import imagine
from tamp.attempt import deepest_path, imagine_rows, recording
from tamp.problem import load_problem
from tamp.solver import solve
from tests.tamp.scenes import BOXED

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def boxed_failure(tmp_path_factory):
    from tamp.registry import domain_of

    path = tmp_path_factory.mktemp("boxed") / "boxed.yaml"
    path.write_text(BOXED)
    problem = load_problem(path)
    world = domain_of(problem).make_world(problem)
    result = solve(problem, "geometric", seed=0, max_iterations=40, world=world)
    assert not result.solved
    return result, world


def test_the_deepest_attempt_of_a_failed_search_is_the_pick_that_refined(boxed_failure):
    result, world = boxed_failure
    path = deepest_path(result.search)
    assert [str(e.action) for e, _ in path] == ["pick(red)"] and all(c.refinement.ok for _, c in path)
    collisions, result.diagnosis.collisions = result.diagnosis.collisions, {}  # as a failure of another rule
    try:
        frames, caption = recording(result, world)
    finally:
        result.diagnosis.collisions = collisions
    assert caption.startswith(f"FAILED: {result.reason}. This recording shows the deepest attempt: pick(red) refined")
    assert "tried next: place(red,on=blue) (0 of" in caption
    assert len(frames) > 10 and frames[-1][1].held == "red"  # the replayed pick ends holding red
    assert all(b >= a for (a, _), (b, _) in zip(frames, frames[1:]))


def test_a_failure_for_goals_in_collision_records_the_colliding_attempt_with_its_bodies_in_red(boxed_failure):
    """As MoveIt shows a colliding goal: the recording is the bottleneck option's goal configuration, and the
    bodies in contact there (the gripper, blue's walls) are the ones coloured."""
    from tamp.attempt import colliding_bodies

    result, world = boxed_failure
    frames, caption = recording(result, world)
    option = result.diagnosis.bottlenecks(1)[0][0]
    assert len(frames) == 1 and not world.collision_free(frames[0][1].q, frames[0][1])
    assert caption.startswith(f"FAILED: {result.reason}. This recording shows {option}'s goal in collision")
    bodies = colliding_bodies(result)
    assert {"wall_n", "wall_s"} <= bodies and bodies & {"gripper_palm", "left_finger", "right_finger"}
    assert all(name in bodies for pair in world.colliding_pairs(frames[0][1].q, frames[0][1]) for name in pair)


def test_the_imagine_rows_of_a_failed_search_show_its_attempted_steps(boxed_failure):
    result, _ = boxed_failure
    rows, title = imagine_rows(result.search)
    assert len(rows) == 2 and title.startswith("no plan: the deepest attempt (1 option refined")
    assert [e["action"] for e in rows[0]["entries"] if e["status"] == "attempted"] == ["pick(red)"]
    assert rows[0]["actual"] is not None and rows[1]["entries"]
    assert all(e["status"] != "chosen" for row in rows for e in row["entries"])


class _SolidWorld:
    """A world whose every render is one colour (the grid's tiles are then easy to find)."""

    def render(self, state):
        return np.full((64, 64, 3), (10, 200, 30), np.uint8)


def test_the_grid_draws_upscaled_tiles_with_each_row_s_labels_above_its_own_tiles(tmp_path):
    import matplotlib.image

    image = np.zeros((64, 64, 3), np.uint8)
    image[:32] = (250, 0, 0)  # the top half red: the upscaled tile is half red, half black, sharp
    entry = {"action": "pick(red)", "score": 0.5, "status": "infeasible", "image": image}
    rows = [{"state": None, "entries": [entry], "actual": None} for _ in range(3)]
    png = imagine.imagination_grid(_SolidWorld(), rows, tmp_path / "grid.png", per_row=1, title="a title")
    px = (matplotlib.image.imread(png)[..., :3] * 255).round().astype(int)
    row_px = imagine.LABEL_PX + imagine.TILE_PX + imagine.GAP_PX
    assert px.shape[:2] == (imagine.HEADER_PX + 3 * row_px, imagine.GAP_PX + 3 * (imagine.TILE_PX + imagine.GAP_PX))
    left = imagine.GAP_PX + 2 * (imagine.TILE_PX + imagine.GAP_PX)  # the imagined goal's column
    for r in range(3):
        top = imagine.HEADER_PX + r * row_px + imagine.LABEL_PX
        now = px[top + 4: top + imagine.TILE_PX - 4, imagine.GAP_PX + 4: imagine.GAP_PX + imagine.TILE_PX - 4]
        assert (now == (10, 200, 30)).all()  # the "now" tile: no label drawn over it
        goal = px[top + 4: top + imagine.TILE_PX - 4, left + 4: left + imagine.TILE_PX - 4]
        half = imagine.TILE_PX // 2 - 4
        assert (goal[:half - 2] == (250, 0, 0)).all() and (goal[half + 2:] == 0).all()  # nearest, not blurred
        band = px[top - imagine.LABEL_PX + 2: top - 2, left: left + imagine.TILE_PX]
        assert (band.sum(axis=2) < 500).any()  # this row's label, in this row's band


def test_the_html_of_a_failed_solve_is_written_and_says_so(tmp_path):
    path, html = tmp_path / "boxed.yaml", tmp_path / "boxed.html"
    path.write_text(BOXED)
    r = subprocess.run([sys.executable, "-m", "tamp.solve", str(path), "--sampler", "geometric", "--iterations", "40",
                        "-q", "--html", str(html)], cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert r.returncode == 1 and f"wrote {html}" in r.stdout, r.stdout + r.stderr
    note = r.stderr.strip()
    assert note.startswith(f"note: {html}: FAILED: no plan") and "goal in collision, the colliding bodies in red" in note
    page = html.read_text()
    assert "<title>FAILED: no plan" in page and 'id="tamp-caption"' in page and "the colliding bodies in red" in page


def test_a_plan_that_failed_verification_records_its_failed_run_and_says_so():
    from tamp.plan import Plan, SearchStats, SolveResult

    frames = [(0.0, "start"), (1.0, "toppled")]
    failed = SolveResult("p", 0, "geometric", True, False, Plan((), ()), SearchStats(), "in physics: red toppled",
                         frames)
    assert recording(failed, world=None) == (frames, "FAILED: in physics: red toppled. This recording shows the run "
                                                     "that failed")
    passed = SolveResult("p", 0, "geometric", True, True, Plan((), ()), SearchStats(), "", frames,
                         verification={"kind": "physics"})
    # a successful run's page says what it shows (its <title> was "Drake MeshCat", and it had no caption)
    assert recording(passed, world=None) == (frames, "p (seed 0): SUCCESS, 0 options, 0.0 s of motion, verified in "
                                                     "physics; sampler geometric")
