"""learned.data: how a multi-dataset stream orders its shards."""
from pathlib import Path

from learned.data import interleave


def test_interleave_spreads_each_dataset_evenly_and_keeps_its_order():
    shards = [Path(f"a/{i}") for i in range(6)] + [Path(f"b/{i}") for i in range(3)]
    out = interleave(shards, lambda s: s.parts[0])
    assert sorted(out) == sorted(shards)
    assert [s for s in out if s.parts[0] == "a"] == shards[:6]           # each dataset's own (shuffled) order kept
    assert all({s.parts[0] for s in out[i:i + 3]} == {"a", "b"} for i in range(0, 9, 3))  # every 3 hold both
    assert interleave(shards[:6], lambda s: s.parts[0]) == shards[:6]   # one dataset: unchanged
