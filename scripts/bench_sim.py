"""Benchmark the PyBullet pushing simulator: random valid pushes on one shape, single process.

Usage::

    python scripts/bench_sim.py                 # 300 pushes on U
    python scripts/bench_sim.py --pushes 1000 --shape M --seed 3
    python scripts/bench_sim.py --profile       # also print the top functions by cumulative time
    python scripts/bench_sim.py --set solver_iterations=50 --set time_step=0.002   # SimConfig overrides

Prints pushes per second (every attempted push counts, failed ones too), wall and CPU milliseconds per
push (CPU time is the fairer number on a busy machine), the share of the push wall time spent inside
``p.stepSimulation``, physics steps per push and the failure reasons. A failed push (e.g. the
object pushed out of the workspace) starts a new episode with ``reset``.
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import pstats
import time

import numpy as np

from pushdata.errors import SimulationError
from pushdata.shapes import get_shape
from pushdata.sim import PushSim
from pushdata.sim.config import SimConfig


def _random_action(shape, bounds, rng: np.random.Generator) -> np.ndarray:
    return np.array([
        float(rng.choice(shape.reachable_indices)),
        rng.uniform(-bounds.max_phi, bounds.max_phi),
        rng.uniform(bounds.min_push_length, bounds.max_push_length),
    ])


def run(n_pushes: int, shape_name: str, seed: int, episode_length: int,
        config: SimConfig | None = None) -> dict[str, float]:
    """Run ``n_pushes`` random pushes and return the measured numbers."""
    shape = get_shape(shape_name)
    rng = np.random.default_rng(seed)
    failures: collections.Counter[str] = collections.Counter()
    with PushSim(shape, config or SimConfig()) as sim:
        sim.reset(seed=seed)
        in_episode = 0
        started, cpu_started = time.perf_counter(), time.process_time()
        for _ in range(n_pushes):
            if in_episode >= episode_length:
                sim.reset(seed=int(rng.integers(2**31)))
                in_episode = 0
            try:
                sim.push(_random_action(shape, sim.action_bounds, rng))
                in_episode += 1
            except SimulationError as exc:
                failures[exc.reason] += 1
                sim.reset(seed=int(rng.integers(2**31)))
                in_episode = 0
        wall, cpu = time.perf_counter() - started, time.process_time() - cpu_started
        stats = sim.stats
    return {
        "pushes": n_pushes,
        "wall_s": wall,
        "pushes_per_s": n_pushes / wall,
        "ms_per_push": 1e3 * stats.push_seconds / n_pushes,
        "cpu_ms_per_push": 1e3 * cpu / n_pushes,
        "step_share": stats.step_share,
        "steps_per_push": stats.sim_steps / n_pushes,
        "us_per_step": 1e6 * stats.step_seconds / max(stats.sim_steps, 1),
        **{f"failed_{k}": v for k, v in sorted(failures.items())},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pushes", type=int, default=300)
    parser.add_argument("--shape", default="U")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--episode-length", type=int, default=10, help="pushes per episode before a reset")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a numeric SimConfig field, e.g. --set push_speed=0.2")
    parser.add_argument("--profile", action="store_true", help="print the 25 slowest functions (cumulative)")
    args = parser.parse_args()
    overrides = {}
    for item in args.set:
        key, _, value = item.partition("=")
        overrides[key] = float(value)
    config = SimConfig.from_dict({**SimConfig().to_dict(), **overrides})
    profiler = cProfile.Profile() if args.profile else None
    if profiler is not None:
        profiler.enable()
    numbers = run(args.pushes, args.shape, args.seed, args.episode_length, config)
    if profiler is not None:
        profiler.disable()
        pstats.Stats(profiler).sort_stats("cumulative").print_stats(25)
    for key, value in numbers.items():
        print(f"{key:>24}: {value:.4g}" if isinstance(value, float) else f"{key:>24}: {value}")


if __name__ == "__main__":
    main()
