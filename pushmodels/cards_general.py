"""The model card (``README.md``) of a shape-general checkpoint (``pointnet``), in the Hugging Face style.

Written from ``config.json`` alone, like the per-shape cards of :mod:`pushmodels.cards`: the training family,
the held-out generated shapes that picked the epoch, and (when ``scripts/eval_pointnet.py --record`` has run)
the zero-shot and fine-tuned errors on shapes the model never saw.
"""

from __future__ import annotations

import hashlib
from typing import Any

__all__ = ["shape_general_card"]



def _datasets_digest(datasets: list[dict[str, Any]]) -> str:
    """One SHA-256 over the training files' digests, in order (identifies the training data)."""
    return hashlib.sha256("".join(str(d.get("sha256")) for d in datasets).encode()).hexdigest()


def _families_text(family: dict[str, Any]) -> str:
    """``"40 convex, 140 letter, ..."`` from the family record (older checkpoints list the five first families)."""
    counts = family.get("families")
    if not counts:
        return "convex, star, letter, cam, bar"
    return ", ".join(f"{n} {name}" for name, n in counts.items())


def shape_general_card(meta: dict[str, Any], *, name: str, front_matter: Any, license: str,
                       tags: tuple[str, ...]) -> str:
    """The card text of shape-general checkpoint ``name``; :mod:`pushmodels.cards` passes its YAML writer, license
    and tags (so this module does not import it back)."""
    model, metrics = meta.get("model") or {}, meta.get("metrics") or {}
    family, train = meta.get("shape_general") or {}, meta.get("train") or {}
    datasets, split = meta.get("datasets") or [], meta.get("split") or {}
    evaluation = meta.get("evaluation") or {}
    val_mm = metrics.get("best_val_loss_m", float("nan")) * 1e3
    results = [{"type": "mean_point_error_mm", "name": "mean point error on held-out generated shapes, mm per point",
                "value": round(val_mm, 3)}]
    if evaluation:
        results.append({"type": "zero_shot_mean_point_error_mm",
                        "name": f"zero-shot mean point error over {len(evaluation['unseen_shapes'])} unseen shapes",
                        "value": evaluation["zero_shot_mean_mm"]})
    header = {
        "license": license, "library_name": "pushctl", "pipeline_tag": "robotics",
        "tags": [*tags, "pointnet", "zero-shot"],
        "model-index": [{"name": name, "results": [{
            "task": {"type": "robotics", "name": "planar pushing dynamics of unseen shapes (one-step pose prediction)"},
            "dataset": {"type": "pushctl/family", "name": f"{len(split.get('validation_shapes', []))} generated shapes "
                        "held out of training", "split": "validation"},
            "metrics": results}]}],
        "training_data": {"family": "shapes/family", "shapes": family.get("n_shapes"),
                          "validation_shapes": len(split.get("validation_shapes", [])),
                          "files_sha256": _datasets_digest(datasets)},
        "pushctl": {"model": model.get("name"), "shape": "any", "parameters": model.get("n_parameters"),
                    "weights_sha256": meta.get("weights_sha256"), "checkpoint_format": meta.get("format_version"),
                    "package_version": meta.get("package_version"), "torch_version": meta.get("torch_version"),
                    "created": meta.get("created")},
    }
    lines = [f"# {name}: one pushing-dynamics model for any planar shape", "",
             "A shape-general, SE(2)-invariant dynamics model (`pushmodels.pointnet`). A PointNet/DeepSets encoder "
             "reads the shape (outline samples with normals and the body cloud), embedded once per shape; with the "
             "push seen from the body (contact point and normal, the outline around the contact, free ray lengths, "
             "push direction and length) it predicts the body-frame displacement `[dx, dy, dtheta]`, composed onto "
             "the pose.", "",
             f"Trained on {family.get('n_shapes')} generated shapes (`shapes/family`: {_families_text(family)}; "
             f"{family.get('size_range_m', [0, 0])[0]:.2f}-{family.get('size_range_m', [0, 0])[1]:.2f} m), "
             f"{len(split.get('validation_shapes', []))} of them held out to pick the epoch: "
             f"{val_mm:.2f} mm per point on those after {metrics.get('epochs_run')} epochs "
             f"({metrics.get('train_time_s', 0) / 60:.0f} min).", ""]
    if evaluation:
        lines += ["## Shapes it never saw", "",
                  "Held-out test sets (`datasets/test/<shape>-test.h5`, seed 1001, nothing selected on them); "
                  "fine-tuned: `pushctl zoo finetune` on 200 pushes (`datasets/finetune/<shape>.h5`, seed 2001).", "",
                  "| shape | zero-shot mean [mm] | p95 [mm] | fine-tuned mean [mm] | p95 [mm] |",
                  "|---|---|---|---|---|"]
        lines += [f"| {r['shape']} | {r['zero_shot_mean_mm']:.2f} | {r['zero_shot_p95_mm']:.2f} | "
                  f"{r['finetuned_mean_mm']:.2f} | {r['finetuned_p95_mm']:.2f} |" for r in evaluation["unseen_shapes"]]
        lines += [f"| mean | {evaluation['zero_shot_mean_mm']:.2f} | | {evaluation['finetuned_mean_mm']:.2f} | |", "",
                  f"Measured by `{evaluation.get('command')}`.", ""]
    lines += ["## Use", "", "```",
              "pushctl zoo eval pointnet-any --dataset my_part.h5                     # zero-shot on your shape",
              "pushctl control run --task forward --shape my_part.json --checkpoint pointnet-any",
              "pushctl zoo finetune pointnet-any --dataset my_part.h5 --out checkpoints/pointnet-my_part", "```",
              "```python", "import pushdata, pushmodels",
              f'checkpoint = pushmodels.resolve_checkpoint("{name}")',
              'model = checkpoint.model.for_shape(pushdata.get_shape("my_part.json"))   # the same weights, your shape',
              "```", "A shape whose size, bounding-box aspect or area lies outside the training family gets a "
              "warning line.", "", "## Retrain", "", "```",
              "# the shape files are in git: shapes/family/README.md gives the commands that wrote them",
              "pushctl dataset build --shape shapes/family --trajectories 20 --seed 0 --workers 2 --out data/family",
              str(train.get("command") or "pushctl zoo train --model pointnet --dataset data/family"), "```", ""]
    return front_matter(header) + "\n" + "\n".join(lines)
