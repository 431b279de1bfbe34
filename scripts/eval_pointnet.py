"""Zero-shot and fine-tuned errors of the shape-general zoo model on shapes it never saw.

Usage: python scripts/eval_pointnet.py [--checkpoint pushmodels/zoo/pointnet-any] [--record]

For each unseen shape (U, L, M and the hand-made shapes in ``shapes/handmade``), the one-step mean point error
and its 95th percentile on the held-out test set ``datasets/test/<shape>-test.h5`` (seed 1001, nothing selected
on it): zero-shot, and after ``pushctl zoo finetune`` (its defaults) on the 200 pushes of
``datasets/finetune/<shape>.h5`` (seed 2001). Prints a Markdown table, writes ``results/pointnet_unseen.csv``,
and with ``--record`` stores the numbers in the checkpoint's ``config.json`` (section ``evaluation``) and
rewrites its card. Takes about ten minutes on one CPU thread (about a minute of fine-tuning per shape).
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np

SHAPES = ("U", "L", "M", "cross", "trapezoid", "arrow", "hook")
ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    import torch

    from pushmodels.checkpoint import load_checkpoint, write_model_card
    from pushmodels.shape_general import ShapeGeneralConfig, evaluate_shape_set, finetune, load_shape_set

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, default=ROOT / "pushmodels" / "zoo" / "pointnet-any")
    parser.add_argument("--record", action="store_true", help="store the numbers in the checkpoint and its card")
    args = parser.parse_args()
    torch.set_num_threads(1)
    checkpoint = load_checkpoint(args.checkpoint)
    config = ShapeGeneralConfig.for_finetuning(threads=1)  # the defaults of `pushctl zoo finetune`
    rows = []
    for name in SHAPES:
        test_path = ROOT / "datasets" / "test" / f"{name}-test.h5"
        tune_path = ROOT / "datasets" / "finetune" / f"{name}.h5"
        test = load_shape_set([test_path])
        zero = evaluate_shape_set(checkpoint.model.for_shape(test.shapes[0]), test)[name]
        start = time.perf_counter()
        tuned_model, _, _, _ = finetune(checkpoint.model, tune_path, config)  # bound to the shape already
        seconds = time.perf_counter() - start
        tuned = evaluate_shape_set(tuned_model, test)[name]
        rows.append({"shape": name, "test_set": f"datasets/test/{name}-test.h5",
                     "test_sha256": test.sources[0]["sha256"],
                     "transitions": zero["n"], "zero_shot_mean_mm": round(zero["mean_mm"], 3),
                     "zero_shot_p95_mm": round(zero["p95_mm"], 3), "finetuned_mean_mm": round(tuned["mean_mm"], 3),
                     "finetuned_p95_mm": round(tuned["p95_mm"], 3), "finetune_s": round(seconds, 1)})
        print(f"{name}: zero-shot {zero['mean_mm']:.2f} mm (p95 {zero['p95_mm']:.2f}), fine-tuned on 200 pushes "
              f"{tuned['mean_mm']:.2f} mm (p95 {tuned['p95_mm']:.2f}) in {seconds:.0f} s", flush=True)
    mean_zero = float(np.mean([r["zero_shot_mean_mm"] for r in rows]))
    mean_tuned = float(np.mean([r["finetuned_mean_mm"] for r in rows]))
    print("\n| shape | zero-shot mean [mm] | p95 | fine-tuned (200 pushes) mean [mm] | p95 |\n|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['shape']} | {r['zero_shot_mean_mm']:.2f} | {r['zero_shot_p95_mm']:.2f} | "
              f"{r['finetuned_mean_mm']:.2f} | {r['finetuned_p95_mm']:.2f} |")
    print(f"| mean over {len(rows)} shapes | {mean_zero:.2f} | | {mean_tuned:.2f} | |")
    out = ROOT / "results" / "pointnet_unseen.csv"
    with out.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {out}")
    if args.record:
        meta_path = args.checkpoint / "config.json"
        meta = json.loads(meta_path.read_text())
        meta["evaluation"] = {"command": "python scripts/eval_pointnet.py --record", "unseen_shapes": rows,
                              "zero_shot_mean_mm": round(mean_zero, 3), "finetuned_mean_mm": round(mean_tuned, 3),
                              "finetune": {k: v for k, v in config.to_dict().items() if k != "model"}}
        meta_path.write_text(json.dumps(meta, indent=2) + "\n")
        write_model_card(args.checkpoint)
        print(f"recorded in {meta_path} and its README.md")


if __name__ == "__main__":
    main()
