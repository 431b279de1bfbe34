"""Benchmarks of the model zoo: training time, prediction throughput, and the effect of the pose inputs.

Examples::

    python scripts/bench_models.py                       # train + predict on a synthetic 200 x 10 dataset
    python scripts/bench_models.py train --dataset datasets/U.h5
    python scripts/bench_models.py predict --batch 100000 --threads 2
    python scripts/bench_models.py accuracy --dataset datasets/U.h5

``train`` times ``pushmodels.train`` end to end (reading the file, 200 epochs, writing the checkpoint).
Without ``--dataset`` it writes a synthetic U dataset of exactly 200 trajectories x 10 pushes (2000
transitions, the paper's size) whose motions come from a simple kinematic rule, not from the simulator:
right sizes for timing, not for judging accuracy. ``predict`` measures ``model.predict`` on CPU on random
states and actions (no validation, chunks of ``--chunk`` rows, under ``torch.inference_mode``).
``accuracy`` trains both models with and without the pose inputs on a real dataset and prints the best
validation loss. Prints numbers only; no thresholds.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

import pushmodels
from pushdata.format.records import TrajectoryRecord
from pushdata.format.writer import write_dataset
from pushdata.planar import compose
from pushdata.shapes import get_shape


def synthetic_dataset(path: Path, trajectories: int = 200, steps: int = 10, seed: int = 0) -> Path:
    """Write a dataset of the paper's size with a kinematic push rule (for timing only)."""
    shape = get_shape("U")
    rng = np.random.default_rng(seed)
    reachable = shape.reachable_indices
    psi = np.arctan2(shape.perimeter_normals_body[:, 1], shape.perimeter_normals_body[:, 0])
    records = []
    for k in range(trajectories):
        state = np.array([rng.uniform(0.4, 0.6), rng.uniform(-0.1, 0.1), rng.uniform(-math.pi, math.pi)])
        states, actions = [state], []
        for _ in range(steps):
            p = int(rng.choice(reachable))
            phi, length = rng.uniform(-1.0, 1.0), rng.uniform(0.01, 0.06)
            direction = -np.array([math.cos(phi + psi[p]), math.sin(phi + psi[p])])
            lever = shape.perimeter_points_body[p]
            dtheta = 8.0 * length * (lever[0] * direction[1] - lever[1] * direction[0])
            move_body = 0.7 * length * direction
            nxt = compose(state, np.array([move_body[0], move_body[1], dtheta]))
            actions.append([p, phi, length])
            states.append(nxt)
            state = nxt
        records.append(TrajectoryRecord(np.array(states), np.array(actions), "ok", k, k))
    return write_dataset(path, shape, records, seed=seed, sim_config={}, collect_config={"synthetic": True})


def bench_train(dataset: Path | None, models: list[str], epochs: int, batch_size: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        if dataset is None:
            dataset = synthetic_dataset(Path(tmp) / "synthetic_U.h5")
            print("dataset: synthetic U, 200 trajectories x 10 pushes")
        for name in models:
            config = pushmodels.TrainConfig(model=name, epochs=epochs, batch_size=batch_size)
            tic = time.perf_counter()
            result = pushmodels.train(config, dataset, Path(tmp) / name)
            wall = time.perf_counter() - tic
            n = result.metrics
            print(f"train {name:8s}: {n['epochs_run']} epochs, batch {batch_size}, "
                  f"{pushmodels.load_checkpoint(result.out_dir).meta['split']['n_train_transitions']} training "
                  f"transitions: loop {n['train_time_s']:.1f} s, end to end {wall:.1f} s "
                  f"(best val {n['best_val_loss_m'] * 1e3:.2f} mm) [{config.num_threads} torch thread(s)]")


def bench_predict(models: list[str], batch: int, chunk: int, repeats: int) -> None:
    g = torch.Generator().manual_seed(0)
    state = torch.stack([torch.rand(batch, generator=g) * 0.2 + 0.4, torch.rand(batch, generator=g) * 0.2 - 0.1,
                         (torch.rand(batch, generator=g) * 2 - 1) * math.pi], 1)
    action = torch.stack([torch.randint(0, 48, (batch,), generator=g).float(), torch.rand(batch, generator=g) - 0.5,
                          torch.rand(batch, generator=g) * 0.05 + 0.01], 1)
    for name in models:
        model = pushmodels.create(name, "U")
        model.predict(state, action, batch_size=chunk, check=False)  # warm-up
        times = []
        for _ in range(repeats):
            tic = time.perf_counter()
            model.predict(state, action, batch_size=chunk, check=False)
            times.append(time.perf_counter() - tic)
        best, median = min(times), float(np.median(times))
        print(f"predict {name:8s}: batch {batch}, chunks of {chunk}, {torch.get_num_threads()} threads: "
              f"{batch / median / 1e6:.2f} M transitions/s median, {batch / best / 1e6:.2f} M/s best")


def bench_accuracy(dataset: Path, epochs: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name in pushmodels.list_models():
            for pose_inputs in (True, False):
                config = pushmodels.TrainConfig(model=name, epochs=epochs, model_config={"pose_inputs": pose_inputs})
                result = pushmodels.train(config, dataset, Path(tmp) / f"{name}-{pose_inputs}")
                report = pushmodels.evaluate(result.out_dir)
                print(f"accuracy {name:8s} pose_inputs={pose_inputs!s:5s}: best val "
                      f"{result.metrics['best_val_loss_m'] * 1e3:.2f} mm, rollout end "
                      f"{report.final['point_error_mm']['mean']:.1f} mm "
                      f"(no motion: one step {report.no_motion['point_error_mm']['mean']:.1f} mm, end "
                      f"{report.no_motion_final['point_error_mm']['mean']:.1f} mm)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", nargs="?", choices=["all", "train", "predict", "accuracy"], default="all")
    parser.add_argument("--dataset", type=Path, default=None, help="a real .h5 (train/accuracy)")
    parser.add_argument("--models", nargs="+", default=None, help="default: deep for train, all for predict")
    parser.add_argument("--epochs", type=int, default=200)
    parser.add_argument("--batch-size", type=int, default=64, help="training batch size")
    parser.add_argument("--batch", type=int, default=100_000, help="prediction batch")
    parser.add_argument("--chunk", type=int, default=4096, help="prediction chunk size")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--threads", type=int, default=None, help="torch.set_num_threads (default: torch's)")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    if args.what in ("all", "train"):
        bench_train(args.dataset, args.models or ["deep", "baseline"], args.epochs, args.batch_size)
    if args.what in ("all", "predict"):
        bench_predict(args.models or pushmodels.list_models(), args.batch, args.chunk, args.repeats)
    if args.what == "accuracy":
        if args.dataset is None:
            parser.error("accuracy needs --dataset (a simulated file)")
        bench_accuracy(args.dataset, args.epochs)


if __name__ == "__main__":
    main()
