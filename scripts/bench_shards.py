"""Benchmark: open and stream a 1-million-transition sharded dataset; report time and peak memory.

The shards hold synthetic but schema-valid trajectories (random-walk poses, in-bounds actions, clouds that
match the states), written with the real writer: simulating a million pushes would take hours, and the
reader's cost does not depend on where the numbers came from.

    python scripts/bench_shards.py --transitions 1000000 --folder /tmp/pushctl-1M
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

CHILD = r"""
import sys, time
import numpy as np
import pushdata
t0 = time.perf_counter()
ds = pushdata.load(sys.argv[1], validate=False)
t_open = time.perf_counter() - t0
def peak_mb():  # VmHWM: this process's peak resident memory (ru_maxrss would carry the parent's over exec)
    return int(next(l for l in open("/proc/self/status") if l.startswith("VmHWM")).split()[1]) / 1024
rss_open = peak_mb()
t0 = time.perf_counter(); rows = 0; checksum = 0.0
for batch in ds.iter_batches(batch_size=65536, clouds=sys.argv[2] == "1"):
    rows += len(batch); checksum += float(batch.next_state[:, 0].sum())
t_iter = time.perf_counter() - t0
rss = peak_mb()
print(f"{t_open:.3f} {rss_open:.0f} {t_iter:.2f} {rss:.0f} {rows}")
"""


def write_shards(folder: Path, transitions: int, shard_trajectories: int, steps: int, seed: int) -> None:
    """Write ``transitions`` synthetic transitions as shards of ``shard_trajectories`` trajectories."""
    from pushdata import get_shape
    from pushdata.format.records import TrajectoryRecord
    from pushdata.format.sharded import shard_name
    from pushdata.format.writer import write_dataset

    shape = get_shape("U")
    rng = np.random.default_rng(seed)
    n_traj = transitions // steps
    folder.mkdir(parents=True, exist_ok=True)
    for k, lo in enumerate(range(0, n_traj, shard_trajectories)):
        records = []
        for index in range(lo, min(lo + shard_trajectories, n_traj)):
            xy = 0.55 + np.cumsum(rng.normal(0, 0.01, (steps + 1, 2)), axis=0)
            theta = rng.uniform(-np.pi, np.pi, steps + 1)
            actions = np.c_[rng.choice(shape.reachable_indices, steps), rng.uniform(-1.5, 1.5, steps),
                            rng.uniform(0, 0.1, steps)]
            records.append(TrajectoryRecord(np.c_[xy, theta], actions, "ok", index, index))
        write_dataset(folder / shard_name("U", seed, k), shape, records, seed=seed,
                      sim_config={"bounds": {"max_phi": 1.5708, "max_push_length": 0.1}}, collect_config={},
                      overwrite=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--transitions", type=int, default=1_000_000)
    parser.add_argument("--shard-trajectories", type=int, default=5000)
    parser.add_argument("--folder", type=Path, default=Path("/tmp/pushctl-bench-shards"))
    parser.add_argument("--reuse", action="store_true", help="Keep existing shards in --folder.")
    args = parser.parse_args()
    if not (args.reuse and any(args.folder.glob("*.h5"))):
        t0 = time.perf_counter()
        write_shards(args.folder, args.transitions, args.shard_trajectories, steps=10, seed=0)
        print(f"wrote {args.transitions} transitions in {time.perf_counter() - t0:.1f} s")
    size = sum(p.stat().st_size for p in args.folder.glob("*.h5")) / 1e6
    print(f"{len(list(args.folder.glob('*.h5')))} shards, {size:.0f} MB on disk")
    for clouds in ("0", "1"):
        out = subprocess.run([sys.executable, "-c", CHILD, str(args.folder), clouds], capture_output=True, text=True,
                             check=True).stdout.split()
        t_open, rss_open, t_iter, rss, rows = out
        what = "states+actions+clouds" if clouds == "1" else "states+actions"
        print(f"{what:>22}: open {float(t_open) * 1e3:.0f} ms (peak RSS {rss_open} MB), iterate {rows} rows in "
              f"{t_iter} s = {int(rows) / float(t_iter) / 1e6:.2f} M rows/s, peak RSS {rss} MB")
    print("peak RSS includes the interpreter with numpy, h5py and shapely imported (about 55 MB)")


if __name__ == "__main__":
    main()
