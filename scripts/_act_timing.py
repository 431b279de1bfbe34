"""Interleaved timing of MPPI policies' ``act()`` for the planning benchmarks (``bench_field``, ``bench_views``)."""

from __future__ import annotations

import time
from collections.abc import Hashable, Mapping
from typing import Any

import numpy as np


def median_act_ms(policies: Mapping[Hashable, Any], observation: np.ndarray, rounds: int,
                  warmup: int = 2) -> dict[Hashable, float]:
    """Median wall time (ms) of ``policy.act(observation, {})`` for each policy, called in turns for ``rounds``
    rounds so that load changes on a shared machine hit all of them alike; the first ``warmup`` rounds are
    dropped."""
    times: dict[Hashable, list[float]] = {key: [] for key in policies}
    for _ in range(rounds):
        for key, policy in policies.items():
            started = time.perf_counter()
            policy.act(observation, {})
            times[key].append(time.perf_counter() - started)
    return {key: 1e3 * float(np.median(values[warmup:])) for key, values in times.items()}
