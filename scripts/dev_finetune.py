"""Development shapes for fine-tuning choices: zero-shot and fine-tuned errors of a shape-general checkpoint.

Usage: python scripts/dev_finetune.py [--checkpoint pushmodels/zoo/pointnet-any] [--zero-shot-only] [--views V]
       [--epochs E] [--m-folds N]

The fine-tuning defaults (``ShapeGeneralConfig.for_finetuning``) and any change of the shape-general model are
chosen on these shapes, never on ``datasets/test``: ``shapes/handmade/T.json`` and nine generated letters
(``pushctl shape random --count 25 --seed 7 --family letter``, numbers 3, 5, 6, 8, 9, 10, 18, 23 and 24; none is
in ``shapes/family``, seeds 0, 11 and 12). Each gets 200 pushes to fine-tune on (20 trajectories, seed 3001) and 500 to
score (50 trajectories, seed 3002), built once into ``data/dev/`` (gitignored, about 3 minutes). Prints one
line per shape and the means; about 8 minutes with fine-tuning, on one CPU thread.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
from pathlib import Path
from typing import cast

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEV = ROOT / "data" / "dev"
LETTERS = (3, 5, 6, 8, 9, 10, 18, 23, 24)


def _build_dev_data() -> list[str]:
    """Write the dev shapes and their two datasets each into ``data/dev`` unless they are there."""
    letters = DEV / "letters"
    if not letters.is_dir():
        subprocess.run(["pushctl", "shape", "random", "--count", "25", "--seed", "7", "--family", "letter",
                        "--out", str(letters)], check=True)
    names = ["T"]
    shutil.copyfile(ROOT / "shapes" / "handmade" / "T.json", DEV / "T.json")
    for index in LETTERS:
        name = f"letter-s7-{index:04d}"
        shutil.copyfile(letters / f"{name}.json", DEV / f"{name}.json")
        names.append(name)
    for name in names:
        for suffix, trajectories, seed in (("", 20, 3001), ("-test", 50, 3002)):
            out = DEV / f"{name}{suffix}.h5"
            if not out.is_file():
                subprocess.run(["pushctl", "dataset", "build", "--shape", str(DEV / f"{name}.json"),
                                "--trajectories", str(trajectories), "--seed", str(seed), "--workers", "1",
                                "--out", str(out)], check=True)
    return names


def main() -> None:
    import torch

    from pushmodels.checkpoint import load_checkpoint
    from pushmodels.pointnet import PointNetDynamics
    from pushmodels.shape_general import ShapeGeneralConfig, evaluate_shape_set, finetune, load_shape_set

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, default=ROOT / "pushmodels" / "zoo" / "pointnet-any")
    parser.add_argument("--zero-shot-only", action="store_true", help="skip fine-tuning (seconds, not minutes)")
    parser.add_argument("--epochs", type=int, default=None,
                        help="fine-tuning epochs (default: those of `pushctl zoo finetune`)")
    parser.add_argument("--views", type=int, default=None,
                        help="frames the fine-tuned model averages over (default: that of `pushctl zoo finetune`)")
    parser.add_argument("--m-folds", type=int, default=0, metavar="N",
                        help="also fine-tune on N disjoint 20-trajectory (about 200-push) parts of datasets/M.h5 "
                             "(seed 0, the geo-M training file) and score on datasets/finetune/M.h5 (seed 2001): "
                             "M without its test set; about 45 s per fold")
    args = parser.parse_args()
    DEV.mkdir(parents=True, exist_ok=True)
    names = _build_dev_data()
    torch.set_num_threads(1)
    shape_general = cast(PointNetDynamics, load_checkpoint(args.checkpoint).model)
    overrides = {k: v for k, v in (("views", args.views), ("epochs", args.epochs)) if v is not None}
    config = ShapeGeneralConfig.for_finetuning(threads=1, **overrides)
    zero_shot, tuned = [], []
    for name in names:
        test = load_shape_set([DEV / f"{name}-test.h5"])
        error = evaluate_shape_set(shape_general.for_shape(test.shapes[0]), test)[name]["mean_mm"]
        zero_shot.append(error)
        line = f"{name}: zero-shot {error:.2f} mm"
        if not args.zero_shot_only:
            model, _, _, _ = finetune(shape_general, DEV / f"{name}.h5", config)
            tuned.append(evaluate_shape_set(model, test)[name]["mean_mm"])
            line += f", fine-tuned on 200 pushes {tuned[-1]:.2f} mm"
        print(line, flush=True)
    summary = f"mean over {len(names)} dev shapes: zero-shot {np.mean(zero_shot):.2f} mm"
    if tuned:
        summary += f", fine-tuned {np.mean(tuned):.2f} mm (worst {max(tuned):.2f})"
    print(summary)
    if args.m_folds:
        _m_folds(shape_general, config, args.m_folds)


def _m_folds(shape_general: object, config: object, n_folds: int) -> None:
    """Fine-tune on parts of M's training file, score on M's fine-tuning file (never on its test set)."""
    from pushmodels.shape_general import evaluate_shape_set, finetune, load_shape_set

    train = load_shape_set([ROOT / "datasets" / "M.h5"])
    score = load_shape_set([ROOT / "datasets" / "finetune" / "M.h5"])
    errors = []
    for fold in range(n_folds):
        part = train.trajectories(range(20 * fold, 20 * fold + 20))
        model, _, _, _ = finetune(shape_general, part, config)  # type: ignore[arg-type]
        errors.append(evaluate_shape_set(model, score)["M"]["mean_mm"])
        print(f"M fold {fold} ({len(part)} pushes of datasets/M.h5): fine-tuned {errors[-1]:.2f} mm on "
              "datasets/finetune/M.h5", flush=True)
    print(f"M over {n_folds} folds: fine-tuned {np.mean(errors):.2f} mm (range {min(errors):.2f}-{max(errors):.2f})")


if __name__ == "__main__":
    main()
