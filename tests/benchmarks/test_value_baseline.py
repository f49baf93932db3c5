"""benchmarks/value_baseline.py: the progress-only score of a trial's frames, from a small shard of our own."""
import importlib.util
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("value_baseline", ROOT / "benchmarks" / "value_baseline.py")
vb = importlib.util.module_from_spec(spec)
spec.loader.exec_module(vb)


def test_frames_are_scored_by_the_sub_actions_their_goal_still_needs(tmp_path):
    with h5py.File(tmp_path / "shard_00000.h5", "w") as f:
        f["trials/goal"] = [b'{"on": [["a", "b"]], "any_stack": null}', b'{"on": null, "any_stack": 3}']
        f["trials/failure"] = [b"", b"grasp"]
        f["trials/success"] = np.array([1, 0], np.uint8)
        f["frames/trial"] = np.array([0, 0, 1, 1], np.int32)
        f["frames/step"] = np.array([0, 8, 0, 3], np.int16)
        f["frames/success"] = np.array([1, 1, 0, 0], np.uint8)
    scores, success, failures, trials = vb.progress_scores(tmp_path)
    assert scores.tolist() == [-9, -1, -18, -15]  # any_stack 3 stacks two blocks: 18 sub-actions
    assert success.tolist() == [1, 1, 0, 0] and failures == {"grasp": 1} and trials == 2
    assert vb.main([str(tmp_path)]) == 0


def test_a_folder_without_shards_is_one_line(tmp_path):
    from tamp.cli import UserError

    with pytest.raises(UserError, match="no shard_"):
        vb.progress_scores(tmp_path)
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "value_baseline.py"), str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.startswith("error: ") and "Traceback" not in r.stderr
