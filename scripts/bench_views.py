"""Planning time of one MPPI step with a frame-averaged ``pointnet`` (``views`` 1, 2, 4, 8), interleaved in one process.

Usage::

    python scripts/bench_views.py                  # the forward task, pointnet-any bound to U / L / M, 12 rounds
    python scripts/bench_views.py --shapes M --rounds 20

``pushctl zoo finetune`` writes models with ``views = 4`` (the prediction averaged over four body frames, see
:attr:`pushmodels.pointnet.PointNetDynamics.views`); this measures what that costs the planner. For each shape,
:class:`pushcontrol.policy.MPPIPolicy` with the run's defaults (K = 3000, T = 4; the invariant, batched rollout)
plans from the task's start pose with the same weights at each ``views``, in turns. Prints the median ``act()``
time of each after two warm-up rounds, and its ratio to one view. One torch thread.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import torch
from _act_timing import median_act_ms

import pushdata
import pushmodels
from pushcontrol.costs import CostWeights
from pushcontrol.policy import MPPIPolicy
from pushcontrol.run import default_mppi_config
from pushdata.sim.config import ActionBounds
from pushdata.tasks import DEFAULT_WORKSPACE, get_task

VIEWS = (1, 2, 4, 8)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="forward")
    parser.add_argument("--shapes", default="U,L,M")
    parser.add_argument("--rounds", type=int, default=12)
    args = parser.parse_args()
    torch.set_num_threads(1)
    task = get_task(args.task)
    weights = CostWeights(obstacle_margin=0.04)
    bounds = ActionBounds(max_phi=math.pi / 3, max_push_length=0.1, min_push_length=0.0)
    general = pushmodels.resolve_checkpoint("pointnet-any").model
    for name in args.shapes.split(","):
        shape = pushdata.get_shape(name)
        policies = {}
        for views in VIEWS:
            model = general.for_shape(shape).eval()
            model.views = views
            policies[views] = MPPIPolicy(model, task, shape, mppi=default_mppi_config(), weights=weights,
                                         bounds=bounds, workspace=DEFAULT_WORKSPACE, refusal_penalty=10.0)
        median = median_act_ms(policies, np.r_[task.start, task.goal], args.rounds)
        print(f"{args.task} {name}: " + ", ".join(f"views {k} {median[k]:.0f} ms ({median[k] / median[1]:.2f}x)"
                                                 for k in VIEWS), flush=True)


if __name__ == "__main__":
    main()
