"""Benchmark: end-to-end collection throughput of `pushctl dataset build`, per backend and worker count.

Each configuration runs the real CLI in a subprocess (interpreter start, worker start-up, simulation,
HDF5 writing: everything a user waits for) and reports transitions per second; the parallel efficiency is
the 2-worker rate over twice the 1-worker rate. The share of time inside PyBullet's stepSimulation comes
from the simulator's own counters in one extra in-process run.

    python scripts/bench_collect.py --trajectories 100 --backends local ray
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path


def run_build(shape: str, trajectories: int, workers: int, backend: str, out: Path) -> tuple[float, int]:
    """Run the CLI build and return (seconds, transitions)."""
    from pushdata import load

    command = ["pushctl", "dataset", "build", "--shape", shape, "--trajectories", str(trajectories),
               "--workers", str(workers), "--backend", backend, "--out", str(out), "--overwrite"]
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    seconds = time.perf_counter() - start
    return seconds, load(out).n_transitions


def stepping_share(shape: str, pushes: int) -> tuple[float, float]:
    """(pushes per second, share of push time in stepSimulation) over ``pushes`` random pushes in-process."""
    import numpy as np

    from pushdata import get_shape
    from pushdata.collect.trajectory import CollectConfig, collect_trajectory
    from pushdata.sim import PushSim

    config = CollectConfig(trajectories=pushes // 10, steps=10, seed=99)
    with PushSim(get_shape(shape)) as sim:
        start = time.perf_counter()
        for index in range(config.trajectories):
            collect_trajectory(sim, index, config)
        seconds = time.perf_counter() - start
        stats = sim.stats
        return stats.pushes / seconds, float(np.clip(stats.step_share, 0, 1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--shape", default="U")
    parser.add_argument("--trajectories", type=int, default=100)
    parser.add_argument("--backends", nargs="+", default=["local", "ray"])
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="pushctl-bench-"))
    try:
        rates: dict[tuple[str, int], float] = {}
        for backend in args.backends:
            for workers in (1, 2):
                out = folder / f"{backend}{workers}.h5"
                seconds, n = run_build(args.shape, args.trajectories, workers, backend, out)
                rates[(backend, workers)] = n / seconds
                print(f"{backend:>5} backend, {workers} worker(s): {n} transitions in {seconds:.1f} s = "
                      f"{n / seconds:.1f} transitions/s", flush=True)
            if (backend, 1) in rates:
                print(f"{backend:>5} parallel efficiency (2 workers): "
                      f"{rates[(backend, 2)] / (2 * rates[(backend, 1)]):.0%}")
        rate, share = stepping_share(args.shape, 200)
        print(f"in-process single worker: {rate:.1f} pushes/s, {share:.0%} of push time in p.stepSimulation")
    finally:
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()
