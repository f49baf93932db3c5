"""The figure the README leads with: learned vs geometric (true poses) vs uniform samplers on
sampled stack_obstacle worlds not used in training, same time budget, ratios in the same run.

Run: python benchmarks/samplers.py [--seeds 100000:100200] [--time-limit 10] [--workers 1]
(The training set's worlds use 32-bit SeedSequence-derived seeds; this script refuses seeds
that occur in --dataset when one is given.)
"""
import sys

import h5py

sys.argv = [a for a in sys.argv]
if "--seeds" not in sys.argv:
    sys.argv += ["--seeds", "100000:100200"]
if "--samplers" not in sys.argv:
    sys.argv += ["--samplers", "learned,geometric,uniform"]


def _check_unseen() -> None:
    if "--dataset" not in sys.argv:
        return
    i = sys.argv.index("--dataset")
    root = sys.argv[i + 1]
    del sys.argv[i:i + 2]
    from solve import parse_seeds
    from tamp.datagen import open_dataset

    seen = set()
    for path in open_dataset(root, verify_hash=False).shards:
        with h5py.File(path, "r") as f:
            seen.update(int(s) for s in f["trials/seed"][:])
    seeds = parse_seeds(sys.argv[sys.argv.index("--seeds") + 1])
    clash = seen.intersection(seeds)
    if clash:
        raise SystemExit(f"seeds {sorted(clash)[:5]} are training worlds of {root}")
    print(f"none of the {len(seeds)} benchmark seeds is among the {len(seen)} training worlds of {root}")


if __name__ == "__main__":
    _check_unseen()
    from solve import main

    main()
