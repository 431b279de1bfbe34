"""Benchmark pushcontrol.MPPI: planning time per step against pytorch_mppi, and the two integer strategies.

Usage::

    python scripts/bench_mppi.py                       # timing (forward + obstacle task) and strategy comparison
    python scripts/bench_mppi.py --part timing --threads 1 --calls 50
    python scripts/bench_mppi.py --part strategies --seeds 10
    python scripts/bench_mppi.py --model standin       # the paper-layout stand-in MLP instead of pushmodels
    python scripts/bench_mppi.py --part timing --model geo --threads 1   # the invariant geo-U: batched rollout
    python scripts/bench_mppi.py --part timing --model geo --geo-hidden 64,64 --threads 1   # a smaller geo
    python scripts/bench_mppi.py --part closedloop --seeds 5   # run_task in PyBullet, both strategies

Timing: median wall time of ``command()`` over ``--calls`` calls after ``--warmup`` calls, K=1000 samples,
T=10 steps, with the ``baseline`` dynamics model (``pushmodels.create("baseline", shape)``, random weights;
or a stand-in MLP of the same architecture fed the paper's dense one-hot input row) and the task cost
(:class:`pushcontrol.TaskCost`). The same model, cost, K, T, sigma and lambda drive ``pytorch_mppi.MPPI``
(``pip install --no-deps pytorch-mppi arm-pytorch-utilities pytorch-seed``, plus ``scipy``), whose dynamics
round and clip ``p`` to a reachable index, the paper's way.

With ``--model geo`` (the pretrained SE(2)-invariant ``geo-<shape>``) our MPPI predicts all K x T pushes in one
batched call and composes them along the horizon; the table then also shows our sequential rollout of the same
model (``MPPI(..., invariant=False)``) and the ratio pytorch_mppi / ours, side by side in one run.

Strategies: MPPI with ``"round"`` and ``"categorical"`` on the analytic point robot of the tests (n circular
headings, n = 8 as in the tests and n = 48 like the perimeter table; speed up to 0.1 m per step), from the
origin to goals 0.6 m away in 8 directions, one of them across the wrap-around from heading n - 1 to 0;
success is reaching 0.05 m within 20 steps.

Closed loop: :func:`pushcontrol.run.run_task` on the three paper tasks in PyBullet, both strategies, with the
hand-written :class:`~pushcontrol.analytic.KinematicPushModel` or a trained checkpoint (``--checkpoint``).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable

import numpy as np
import torch

from pushcontrol import MPPI, ActionSpace, MPPIConfig, TaskCost, get_task, push_action_space
from pushcontrol.mppi import _CPU_DISPLACEMENT_ROWS
from pushdata.shapes import Shape, get_shape
from pushdata.sim.config import ActionBounds

K, T = 1000, 10
SIGMA = (4.0, 0.3, 0.02)  # p (indices), phi (rad), l (m)
LAMBDA = 0.05


class StandInBaseline(torch.nn.Module):
    """The paper's baseline MLP on its dense input ``[x, y, theta, l, phi, onehot(p) (n_p), p_x^W, p_y^W]``."""

    def __init__(self, shape: Shape) -> None:
        super().__init__()
        self.register_buffer("points", torch.tensor(shape.perimeter_points_body, dtype=torch.float32))
        n_p = len(shape.perimeter_points_body)
        self.n_p = n_p
        self.net = torch.nn.Sequential(torch.nn.Linear(3 + 2 + n_p + 2, 200), torch.nn.ReLU(),
                                       torch.nn.Linear(200, 200), torch.nn.Tanh(), torch.nn.Linear(200, 3))

    def forward(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        p = action[:, 0].long()
        c, s = torch.cos(state[:, 2:3]), torch.sin(state[:, 2:3])
        point = self.points[p]
        world = torch.cat([c * point[:, :1] - s * point[:, 1:], s * point[:, :1] + c * point[:, 1:]], 1)
        onehot = torch.nn.functional.one_hot(p, self.n_p).to(state.dtype)
        x = torch.cat([state, action[:, 2:3], action[:, 1:2], onehot, world + state[:, :2]], dim=1)
        return state + 0.01 * self.net(x)


def make_model(kind: str, shape: Shape, geo_hidden: str = ""
               ) -> tuple[Callable[[torch.Tensor, torch.Tensor], torch.Tensor], str]:
    if kind == "geo" and geo_hidden:  # timing only: an untrained geo of another size
        import pushmodels

        torch.manual_seed(0)
        hidden = [int(w) for w in geo_hidden.split(",")]
        return pushmodels.create("geo", shape, hidden=hidden), f"geo with hidden {hidden}, random weights (invariant)"
    if kind == "geo":
        import pushmodels

        return pushmodels.load_pretrained(f"geo-{shape.name}"), f"pretrained geo-{shape.name} (invariant)"
    if kind in ("auto", "pushmodels"):
        try:
            import pushmodels

            return pushmodels.create("baseline", shape).eval(), "pushmodels.create('baseline', shape)"
        except (ImportError, AttributeError):
            if kind == "pushmodels":
                raise
    torch.manual_seed(0)
    return StandInBaseline(shape).eval(), "stand-in baseline MLP (dense 55-wide one-hot input)"


def median_ms(command: Callable[[], object], calls: int) -> float:
    times = []
    for _ in range(calls):
        start = time.perf_counter()
        command()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def best_of_rounds(contenders: dict[str, Callable[[], object]], warmup: int, calls: int, rounds: int
                   ) -> dict[str, float]:
    """Median ms per call of each contender, the smallest over ``rounds`` interleaved rounds.

    Interleaving and taking the best round keep the comparison fair on a machine whose other load varies.
    """
    for command in contenders.values():
        for _ in range(warmup):
            command()
    best = {name: math.inf for name in contenders}
    for _ in range(rounds):
        for name, command in contenders.items():
            best[name] = min(best[name], median_ms(command, calls))
    return best


def ours(model, cost: TaskCost, space: ActionSpace, strategy: str, state: torch.Tensor,
         invariant: bool | None = None) -> Callable[[], object]:
    config = MPPIConfig(noise_sigma=SIGMA, num_samples=K, horizon=T, lambda_=LAMBDA, discrete_strategy=strategy)
    controller = MPPI(model, cost, space, config, terminal_cost=cost.terminal, invariant=invariant)
    return lambda: controller.command(state)


def theirs(model, cost: TaskCost, space: ActionSpace, state: torch.Tensor) -> Callable[[], object] | None:
    try:
        import pytorch_mppi
    except ImportError:
        return None
    low, high = torch.tensor(space.low), torch.tensor(space.high)
    # Round p and move it to the nearest reachable index inside the dynamics (the paper's way).
    allowed = torch.tensor(space.allowed_mask(0))
    reachable = torch.nonzero(allowed).squeeze(1).float()
    table = reachable[torch.argmin((torch.arange(len(allowed))[:, None] - reachable[None]).abs(), dim=1)]

    def dynamics(s: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        p = table[torch.round(a[:, 0]).clamp(low[0], high[0]).long()]
        return model(s, torch.cat([p[:, None], a[:, 1:]], dim=1))

    def terminal(states: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        return cost.terminal(states[0, :, -1])

    torch.manual_seed(0)  # pytorch_mppi draws from the global RNG
    controller = pytorch_mppi.MPPI(
        dynamics, lambda s, a: cost(s, a), 3, torch.diag(torch.tensor(SIGMA) ** 2), num_samples=K, horizon=T,
        lambda_=LAMBDA, u_min=low, u_max=high, terminal_state_cost=terminal,
        u_init=torch.tensor([float(table[len(allowed) // 2]), 0.0, 0.5 * (space.low[2] + space.high[2])]),
    )
    return lambda: controller.command(state)


def timing(args: argparse.Namespace) -> None:
    shape = get_shape(args.shape)
    model, model_name = make_model(args.model, shape, args.geo_hidden)
    invariant = bool(getattr(model, "invariant", False))
    space = push_action_space(shape, ActionBounds(max_phi=math.pi / 2, max_push_length=0.1))
    print(f"planning time per command(), K={K}, T={T}, shape {shape.name}, model: {model_name}, "
          f"torch {torch.__version__}, {torch.get_num_threads()} thread(s); best of {args.rounds} interleaved "
          f"rounds of the median of {args.calls} calls (ms)")
    if invariant:
        print(f"ours: all K x T displacements at once (in chunks of {_CPU_DISPLACEMENT_ROWS} rows), composed "
              "along the horizon; 'seq.': the same model and MPPI with T sequential calls (invariant=False); "
              "ratio: pytorch_mppi / ours round")
        print(f"{'task':<10} {'ours round':>11} {'ours categ.':>12} {'round seq.':>11} {'pytorch_mppi':>13} "
              f"{'ratio':>6} {'model K x T':>12} {'model x T':>10} {'cost x T':>9}")
    else:
        print(f"{'task':<10} {'ours round':>11} {'ours categ.':>12} {'pytorch_mppi':>13} {'model x T':>10} "
              f"{'cost x T':>9}")
    table = None
    if invariant:
        from pushmodels.tabulated import TabulatedDisplacement

        started = time.perf_counter()
        table = TabulatedDisplacement(model, max_phi=math.pi / 2, min_push_length=0.0, max_push_length=0.1)
        error = table.max_error()
        print(f"tabulated: {table.n_points} x {table.n_phi} x {table.n_l} pushes in "
              f"{time.perf_counter() - started:.2f} s; interpolation error against the network on 20,000 random "
              f"pushes: mean {error['mean_point_error_m'] * 1e3:.4f} mm, max {error['max_point_error_m'] * 1e3:.3f} mm "
              "of cloud-point error")
    rows = torch.tensor(get_task("forward").start).expand(K, 3).contiguous()
    push = torch.tensor([[float(shape.reachable_indices[0]), 0.0, 0.05]]).expand(K, 3).contiguous()
    pushes = push.repeat(T, 1)
    for task_name in ("forward", "obstacle"):
        task = get_task(task_name)
        cost = TaskCost(task, shape)
        state = torch.tensor(task.start, dtype=torch.float32)
        with torch.no_grad():
            contenders = {"round": ours(model, cost, space, "round", state),
                          "categorical": ours(model, cost, space, "categorical", state),
                          "model": lambda: model(rows, push), "cost": lambda c=cost: c(rows, push, 0)}
            if invariant:
                contenders["round_seq"] = ours(model, cost, space, "round", state, invariant=False)
                contenders["round_tab"] = ours(table, cost, space, "round", state)
                tabulated_theirs = theirs(table, cost, space, state)
                if tabulated_theirs is not None:
                    contenders["pytorch_mppi_tab"] = tabulated_theirs
                contenders["batch"] = lambda: [model.displacement(part)  # type: ignore[attr-defined]
                                               for part in torch.split(pushes, _CPU_DISPLACEMENT_ROWS)]
            other = theirs(model, cost, space, state)
            if other is not None:
                contenders["pytorch_mppi"] = other
            best = best_of_rounds(contenders, args.warmup, args.calls, args.rounds)
        other_text = f"{best['pytorch_mppi']:13.1f}" if other is not None else f"{'n/a':>13}"
        if invariant:
            ratio = f"{best['pytorch_mppi'] / best['round']:6.2f}" if other is not None else f"{'n/a':>6}"
            print(f"{task_name:<10} {best['round']:11.1f} {best['categorical']:12.1f} {best['round_seq']:11.1f} "
                  f"{other_text} {ratio} {best['batch']:12.1f} {T * best['model']:10.1f} {T * best['cost']:9.1f}")
            if other is not None:
                print(f"{'':<10} tabulated: ours round {best['round_tab']:.1f} ms, pytorch_mppi on the same table "
                      f"{best.get('pytorch_mppi_tab', float('nan')):.1f} ms; pytorch_mppi (network) / ours "
                      f"(table) = {best['pytorch_mppi'] / best['round_tab']:.2f}, pytorch_mppi (table) / ours "
                      f"(table) = {best.get('pytorch_mppi_tab', float('nan')) / best['round_tab']:.2f}")
        else:
            print(f"{task_name:<10} {best['round']:11.1f} {best['categorical']:12.1f} {other_text} "
                  f"{T * best['model']:10.1f} {T * best['cost']:9.1f}")
    if "pytorch_mppi" not in contenders:
        print("pytorch_mppi not installed: pip install --no-deps pytorch-mppi arm-pytorch-utilities pytorch-seed; "
              "pip install scipy")


# ---------------------------------------------------------------------- integer strategies, analytic robot
MAX_SPEED = 0.1


def _stepper(n_directions: int) -> Callable[[torch.Tensor, torch.Tensor], torch.Tensor]:
    def step(state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        angle = 2.0 * math.pi * action[:, 0] / n_directions
        return state + action[:, 1:2] * torch.stack([torch.cos(angle), torch.sin(angle)], dim=1)

    return step


def strategies(args: argparse.Namespace) -> None:
    goal_angles = [2 * math.pi * (k + 0.5) / 8 for k in range(8)]  # 8 goals; the last one sits across the wrap
    print(f"integer strategies on the analytic point robot (heading index d of n, circular; speed <= 0.1 m): "
          f"{len(goal_angles)} goals 0.6 m away x {args.seeds} seeds, K=256, T=8, success = 0.05 m in 20 steps")
    print(f"{'n':>3} {'sigma_d':>7} {'strategy':<12} {'success':>8} {'mean steps':>11} {'final dist (m)':>15} "
          f"{'wrap-goal success':>18}")
    for n_directions, sigma_d in ((8, 1.5), (48, 4.0)):
        step = _stepper(n_directions)
        space = ActionSpace(low=(0, 0.0), high=(n_directions - 1, MAX_SPEED), discrete=(0,), circular=(0,))
        for strategy in ("round", "categorical"):
            successes, steps, finals, wrap = 0, [], [], 0
            for angle in goal_angles:
                goal = 0.6 * torch.tensor([math.cos(angle), math.sin(angle)])
                cost = lambda x, u, t, g=goal: torch.linalg.vector_norm(x - g, dim=1)  # noqa: E731
                for seed in range(args.seeds):
                    config = MPPIConfig(noise_sigma=(sigma_d, 0.04), num_samples=256, horizon=8, lambda_=0.02,
                                        discrete_strategy=strategy, seed=seed)
                    controller = MPPI(step, cost, space, config)
                    state, reached = torch.zeros(2), None
                    for i in range(20):
                        state = step(state[None], controller.command(state)[None])[0]
                        if float(torch.linalg.vector_norm(state - goal)) < 0.05:
                            reached = i + 1
                            break
                    finals.append(float(torch.linalg.vector_norm(state - goal)))
                    if reached is not None:
                        successes += 1
                        steps.append(reached)
                        wrap += angle == goal_angles[-1]
            total = len(goal_angles) * args.seeds
            mean_steps = f"{np.mean(steps):.2f}" if steps else "-"
            print(f"{n_directions:>3} {sigma_d:7.1f} {strategy:<12} {successes / total:8.0%} {mean_steps:>11} "
                  f"{np.mean(finals):15.3f} {wrap / args.seeds:18.0%}")


# ---------------------------------------------------------------------- closed loop in PyBullet
def closed_loop(args: argparse.Namespace) -> None:
    from pushcontrol.analytic import KinematicPushModel
    from pushcontrol.run import RunConfig, default_mppi_config, run_task
    from pushdata.sim import PushSim

    print(f"closed loop in PyBullet, model: {args.checkpoint or 'KinematicPushModel (hand-written)'}, "
          f"{args.seeds} seeds per cell, K={K}, T={T}; mean steps of the successful runs (successes/runs)")
    shapes = [args.shape] if args.checkpoint else ["U", "L", "M"]
    print(f"{'shape':<6} {'task':<9} {'round':>16} {'categorical':>16} {'plan ms/step (r / c)':>22}")
    for shape_name in shapes:
        shape = get_shape(shape_name)
        if args.checkpoint:
            import pushmodels

            model = pushmodels.load_checkpoint(args.checkpoint, expect_shape=shape).model
        else:
            model = KinematicPushModel(shape)
        with PushSim(shape) as sim:
            for task_name in ("forward", "rotate", "obstacle"):
                cells, plan = [], []
                for strategy in ("round", "categorical"):
                    results = [run_task(get_task(task_name), model, sim,
                                        RunConfig(mppi=default_mppi_config(discrete_strategy=strategy, seed=seed)))
                               for seed in range(args.seeds)]
                    steps = [r.steps for r in results if r.success]
                    mean = f"{np.mean(steps):.1f}" if steps else "-"
                    cells.append(f"{mean} ({len(steps)}/{len(results)})")
                    plan.append(1e3 * sum(r.planning_seconds for r in results) / max(1, sum(r.steps for r in results)))
                print(f"{shape_name:<6} {task_name:<9} {cells[0]:>16} {cells[1]:>16} {plan[0]:11.1f} / {plan[1]:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("all", "timing", "strategies", "closedloop"), default="all")
    parser.add_argument("--checkpoint", default="", help="closedloop: a model checkpoint folder (default: the "
                        "hand-written KinematicPushModel)")
    parser.add_argument("--model", choices=("auto", "pushmodels", "standin", "geo"), default="auto",
                        help="timing: baseline (random weights), the stand-in MLP, or the pretrained geo-<shape>")
    parser.add_argument("--geo-hidden", default="", help="timing with --model geo: an untrained geo with these "
                        "hidden widths, e.g. 64,64 (default: the pretrained geo-<shape>, 256,256,256)")
    parser.add_argument("--shape", default="U")
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: leave torch's default)")
    parser.add_argument("--calls", type=int, default=50)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=3, help="timing: interleaved rounds (the best is kept)")
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    if args.part in ("all", "timing"):
        timing(args)
    if args.part in ("all", "strategies"):
        strategies(args)
    if args.part in ("all", "closedloop"):
        closed_loop(args)


if __name__ == "__main__":
    main()
