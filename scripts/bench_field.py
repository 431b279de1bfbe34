"""Planning time of one MPPI step with and without the cost-to-go field (issue 11), interleaved in one process.

Usage::

    python scripts/bench_field.py                  # the obstacle task, deep-U/L/M, 12 rounds
    python scripts/bench_field.py --task wall --rounds 20

For each shape, two :class:`pushcontrol.policy.MPPIPolicy` of the run's defaults (K = 3000, T = 4) plan from the
task's start pose in turns: one with the task cost alone (the planner before the field), one with the
:class:`pushcontrol.navigation.PlannerCost` that ``run_task`` uses (the field's detour, the short-push and the
reach penalties). Prints the median ``act()`` time of each after two warm-up rounds, and the field's build time.
One torch thread.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import torch
from _act_timing import median_act_ms

import pushdata
import pushmodels
from pushcontrol.costs import CostWeights, TaskCost
from pushcontrol.field import FieldConfig, build_field
from pushcontrol.navigation import NavigationConfig, PlannerCost
from pushcontrol.policy import MPPIPolicy
from pushcontrol.run import default_mppi_config
from pushdata.sim.config import ActionBounds
from pushdata.sim.simulator import REACH_M
from pushdata.tasks import DEFAULT_WORKSPACE, get_task


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="obstacle")
    parser.add_argument("--shapes", default="U,L,M")
    parser.add_argument("--rounds", type=int, default=12)
    args = parser.parse_args()
    torch.set_num_threads(1)
    task, nav = get_task(args.task), NavigationConfig()
    weights = CostWeights(obstacle_margin=0.04)
    bounds = ActionBounds(max_phi=math.pi / 3, max_push_length=0.1, min_push_length=0.0)
    reach = (REACH_M[0] + nav.reach_margin, REACH_M[1] - nav.reach_margin)
    for name in args.shapes.split(","):
        shape = pushdata.get_shape(name)
        model = pushmodels.load_pretrained(f"deep-{name}")
        started = time.perf_counter()
        field = build_field(task, shape, FieldConfig(), workspace=DEFAULT_WORKSPACE)
        build = time.perf_counter() - started
        costs = {"without": None,
                 "with": PlannerCost(TaskCost(task, shape, weights, workspace=DEFAULT_WORKSPACE), field,
                                     min_push_length=nav.min_push_length, short_push_penalty=nav.short_push_penalty,
                                     workspace=DEFAULT_WORKSPACE, reach=reach, reach_penalty=nav.reach_penalty,
                                     standoff=0.01 + shape.pusher_radius)}
        policies = {k: MPPIPolicy(model, task, shape, mppi=default_mppi_config(), weights=weights, bounds=bounds,
                                  workspace=DEFAULT_WORKSPACE, refusal_penalty=10.0, cost=c) for k, c in costs.items()}
        median = median_act_ms(policies, np.r_[task.start, task.goal], args.rounds)
        print(f"{args.task} {name}: without the field {median['without']:.1f} ms, with {median['with']:.1f} ms "
              f"({median['with'] / median['without']:.2f}x); field {field.shape} built in {build:.2f} s")


if __name__ == "__main__":
    main()
