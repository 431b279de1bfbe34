"""Model cards in the Hugging Face style: the ``README.md`` of a checkpoint folder.

A card is Markdown with YAML front matter (between two ``---`` lines) that the Hugging Face Hub reads:
``license``, ``library_name``, ``pipeline_tag``, ``tags``, a ``model-index`` with the validation metrics,
and ``training_data`` (the dataset file, its SHA-256, schema version and sizes), so a checkpoint folder can
be published as it is. :func:`model_card` builds the text from a checkpoint's ``config.json`` content;
:func:`pushmodels.save_checkpoint` writes it into every folder it writes, and
:func:`pushmodels.checkpoint.write_model_card` (re)writes it for an existing folder without touching any other
file.

:func:`front_matter` is the small YAML writer both the model cards and the dataset cards
(``scripts/dataset_card.py``) use: mappings, lists and plain scalars, strings quoted unless they are plain
words, so the result parses with any YAML reader (``yaml.safe_load``) and needs no YAML package to write.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

from pushdata.errors import PushctlError
from pushmodels.config import TrainConfig

__all__ = ["CARD_FILE", "LICENSE", "MODEL_TAGS", "front_matter", "model_card"]

CARD_FILE = "README.md"
"""The card's file name in a checkpoint folder (what the Hugging Face Hub shows)."""
LICENSE = "mit"
"""The license of pushctl's code, models and datasets (see ``LICENSE``)."""
MODEL_TAGS = ("robotics", "pushing", "planar-pushing", "pybullet", "franka-panda", "dynamics-model", "pytorch",
              "safetensors", "mppi")
"""Tags of every model card."""

_PLAIN = re.compile(r"^[A-Za-z_][A-Za-z0-9_.+/-]*$")
_YAML_WORDS = {"y", "n", "yes", "no", "on", "off", "true", "false", "null", "nan", "inf"}
_CLI_FLAGS = {"epochs": "--epochs", "batch_size": "--batch-size", "lr": "--lr", "val_fraction": "--val-fraction",
              "split_seed": "--split-seed", "seed": "--seed", "early_stopping": "--early-stopping",
              "device": "--device"}


def front_matter(data: dict[str, Any]) -> str:
    """``data`` as a YAML front-matter block: ``---``, the YAML, ``---`` and a newline.

    Args:
        data: nested dicts and lists of ``str``, ``int``, ``float``, ``bool`` and ``None`` (NaN and
            infinities are written as ``null``).
    """
    return "---\n" + "".join(_mapping(data, 0)) + "---\n"


def _scalar(value: Any) -> str:
    if value is None or isinstance(value, bool):
        return {None: "null", True: "true", False: "false"}[value]
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else "null"
    text = str(value)
    if _PLAIN.match(text) and text.lower() not in _YAML_WORDS:
        return text
    return json.dumps(text)  # a JSON string is a valid double-quoted YAML scalar


def _mapping(data: dict[str, Any], indent: int) -> list[str]:
    pad, lines = " " * indent, []
    for key, value in data.items():
        key_text = _scalar(str(key))
        if isinstance(value, dict) and value:
            lines += [f"{pad}{key_text}:\n", *_mapping(value, indent + 2)]
        elif isinstance(value, (list, tuple)) and value:
            lines += [f"{pad}{key_text}:\n", *_sequence(list(value), indent)]
        elif isinstance(value, (dict, list, tuple)):
            lines.append(f"{pad}{key_text}: {'{}' if isinstance(value, dict) else '[]'}\n")
        else:
            lines.append(f"{pad}{key_text}: {_scalar(value)}\n")
    return lines


def _sequence(items: list[Any], indent: int) -> list[str]:
    pad, lines = " " * indent, []
    for item in items:
        if isinstance(item, dict) and item:
            inner = _mapping(item, indent + 2)
            lines += [f"{pad}- {inner[0].lstrip()}", *inner[1:]]
        elif isinstance(item, (list, tuple)) and item:
            inner = _sequence(list(item), indent + 2)
            lines += [f"{pad}- {inner[0].lstrip()}", *inner[1:]]
        else:
            lines.append(f"{pad}- {_scalar(item)}\n")
    return lines


def _mm(value: Any) -> float | None:
    return round(float(value) * 1e3, 3) if isinstance(value, (int, float)) and math.isfinite(value) else None


def model_card(meta: dict[str, Any], *, name: str) -> str:
    """The ``README.md`` text of checkpoint ``name`` described by ``meta`` (the ``config.json`` content).

    Sections the meta lacks (``metrics``, ``dataset``, ``split`` when not written by training) are left out
    of the card rather than invented.
    """
    if meta.get("shape_general"):  # one model for any shape: its own card
        from pushmodels.cards_general import shape_general_card

        return shape_general_card(meta, name=name, front_matter=front_matter, license=LICENSE, tags=MODEL_TAGS)
    model = meta.get("model") or {}
    shape = meta.get("shape") or {}
    metrics = meta.get("metrics") or {}
    dataset = meta.get("dataset") or {}
    split = meta.get("split") or {}
    train = meta.get("train") or {}
    arch, shape_name = str(model.get("name", "?")), str(shape.get("name", "?"))
    data_file = Path(str(dataset["path"])).name if dataset.get("path") else None
    header: dict[str, Any] = {
        "license": LICENSE,
        "library_name": "pushctl",
        "pipeline_tag": "robotics",
        "tags": [*MODEL_TAGS, f"shape-{shape_name}"],
    }
    results = _metric_entries(metrics)
    if results:
        held_out = (f"{data_file}, {split.get('n_val_transitions', '?')} transitions of "
                    f"{len(split.get('validation_trajectories', []))} held-out trajectories")
        header["model-index"] = [{"name": name, "results": [{
            "task": {"type": "robotics", "name": "planar pushing dynamics (one-step pose prediction)"},
            "dataset": {"type": f"pushctl/{shape_name}", "name": held_out, "split": "validation"},
            "metrics": results,
        }]}]
    if dataset:
        header["training_data"] = {
            "file": data_file, "sha256": dataset.get("sha256"), "schema_version": dataset.get("schema_version"),
            "trajectories": dataset.get("n_trajectories"), "transitions": dataset.get("n_transitions"),
            "seed": dataset.get("seed"), "validation_trajectories": len(split.get("validation_trajectories", [])),
        }
    header["pushctl"] = {
        "model": arch, "shape": shape_name, "parameters": model.get("n_parameters"),
        "perimeter_points": shape.get("n_perimeter"), "weights_sha256": meta.get("weights_sha256"),
        "checkpoint_format": meta.get("format_version"), "package_version": meta.get("package_version"),
        "torch_version": meta.get("torch_version"), "created": meta.get("created"),
    }
    described = dict(model, shape_info=shape)
    return front_matter(header) + "\n" + _body(name, arch, shape_name, described, metrics, dataset, split, train,
                                               data_file)


def _metric_entries(metrics: dict[str, Any]) -> list[dict[str, Any]]:
    entries = []
    for key, kind, label in (
        ("best_val_loss_m", "mean_point_error_mm", "mean point error, mm per point (validation, best epoch)"),
        ("final_val_loss_m", "mean_point_error_mm_final_epoch",
         "mean point error, mm per point (validation, final epoch)"),
    ):
        value = _mm(metrics.get(key))
        if value is not None:
            entries.append({"type": kind, "name": label, "value": value})
    return entries


def _train_command(arch: str, data_file: str | None, train: dict[str, Any]) -> str:
    parts = ["pushctl zoo train", f"--model {arch}", f"--dataset {data_file or 'DATASET.h5'}"]
    if train:
        defaults = _train_defaults(arch)
        for key, flag in _CLI_FLAGS.items():
            if key in train and train[key] != defaults.get(key) and train[key] is not None:
                parts.append(f"{flag} {train[key]}")
    return " ".join(parts)


def _train_defaults(arch: str) -> dict[str, Any]:
    """What ``pushctl zoo train --model arch`` uses when an option is not given (the model's own epochs and lr)."""
    defaults = TrainConfig().to_dict()
    try:
        config = TrainConfig(model=arch)
        defaults.update(epochs=config.resolved_epochs(), lr=config.resolved_lr())
    except PushctlError:  # an architecture this installation does not register
        pass
    return defaults


def _body(name: str, arch: str, shape_name: str, model: dict[str, Any], metrics: dict[str, Any],
          dataset: dict[str, Any], split: dict[str, Any], train: dict[str, Any], data_file: str | None) -> str:
    shape = model.get("shape_info") or {}
    lines = _use_section(name, arch, shape_name, model, shape)
    if dataset:
        lines += _data_section(arch, dataset, split, train, data_file)
    if metrics:
        lines += _metrics_section(metrics, shape)
    lines += _closing_sections(shape_name, dataset)
    return "\n".join(lines)


def _use_section(name: str, arch: str, shape_name: str, model: dict[str, Any], shape: dict[str, Any]) -> list[str]:
    """The title, what the model does, and how to load it."""
    radius = shape.get("pusher_radius")
    rod_mm = f"{2000 * radius:.0f} mm" if isinstance(radius, (int, float)) else "thin"
    return [
        f"# {name}: pushing dynamics of the {shape_name} shape",
        "",
        f"A `{arch}` dynamics model ({model.get('n_parameters', '?')} parameters) trained with pushctl: given "
        "the pose `x_t = [x, y, theta]` (m, m, rad; world "
        "frame) of the planar object and a push `u_t = [p, phi, l]` (perimeter point index, angle to the inward "
        f"normal in rad, push length in m), it predicts the pose `x_t+1` after a Franka Panda pushed the "
        f"**{shape_name}** shape with a {rod_mm} rod in PyBullet. It is meant for model-predictive control "
        "(pushctl's MPPI) and for studying learned pushing dynamics.",
        "",
        "## Use",
        "",
        "```python",
        "import pushmodels",
        f"model = pushmodels.load_checkpoint(\"path/to/{name}\").model   # eval mode, on the CPU",
        "next_state = model(state, action)                  # (B, 3) world poses from (B, 3), (B, 3)",
        "```",
        f"A checkpoint of the pushctl zoo also loads as `pushmodels.create(\"{arch}\", \"{shape_name}\", "
        "pretrained=True)`. Loading reads only safetensors and JSON (no pickle) and refuses a shape whose "
        "perimeter table differs from the one this model was trained with.",
        "",
    ]


def _data_section(arch: str, dataset: dict[str, Any], split: dict[str, Any], train: dict[str, Any],
                  data_file: str | None) -> list[str]:
    """The training data (file, SHA-256, size, split) and the command that trains the model again."""
    return [
        "## Training data",
        "",
        "| | |",
        "|---|---|",
        f"| file | `{data_file}` (pushdata schema {dataset.get('schema_version', '?')}) |",
        f"| SHA-256 | `{dataset.get('sha256', '?')}` |",
        f"| size | {dataset.get('n_trajectories', '?')} trajectories, {dataset.get('n_transitions', '?')} "
        f"transitions, collection seed {dataset.get('seed', '?')} |",
        f"| split | {split.get('n_train_trajectories', '?')} trajectories for training, "
        f"{len(split.get('validation_trajectories', []))} held out (split seed {split.get('seed', '?')}) |",
        "",
        "Train it again with",
        "```",
        _train_command(arch, data_file, train),
        "```",
        "",
    ]


def _metrics_section(metrics: dict[str, Any], shape: dict[str, Any]) -> list[str]:
    """The held-out point errors of the kept and the final epoch."""
    best, final = _mm(metrics.get("best_val_loss_m")), _mm(metrics.get("final_val_loss_m"))
    return [
        "## Metrics",
        "",
        f"Mean distance between the shape's {shape.get('n_cloud', '?')} cloud points at the predicted and the "
        "simulated pose, one push "
        "ahead, on the held-out trajectories (the loss (3) of the paper, in mm per point):",
        "",
        "| | |",
        "|---|---|",
        f"| best epoch ({metrics.get('best_epoch', '?')}), kept | {_fmt(best)} mm |",
        f"| final epoch ({metrics.get('epochs_run', '?')}) | {_fmt(final)} mm |",
        f"| training time | {_fmt(metrics.get('train_time_s'), 1)} s |",
        "",
        "The validation split also chose the kept epoch, so the first number is slightly optimistic. "
        "`pushctl zoo eval` reports rollout and rotation errors too.",
        "",
    ]


def _closing_sections(shape_name: str, dataset: dict[str, Any]) -> list[str]:
    """Limitations, files and license."""
    friction = (dataset.get("sim_config") or {}).get("friction_model", "?")
    return [
        "## Limitations",
        "",
        f"- Only for the {shape_name} shape with its perimeter table (the push point `p` is an index into it).",
        f"- Trained on simulated pushes only (PyBullet, friction model `{friction}`); not checked on a real robot.",
        "- Actions outside the training bounds (`|phi| <= pi/2`, `0 <= l <= 0.1` m) are extrapolation.",
        "",
        "## Files",
        "",
        "`model.safetensors` (weights), `config.json` (architecture, shape, normalisation, provenance, metrics), "
        "`history.csv` and `loss.png` (training curves) when written by training.",
        "",
        "## License",
        "",
        "MIT.",
        "",
    ]


def _fmt(value: Any, decimals: int = 2) -> str:
    return f"{value:.{decimals}f}" if isinstance(value, (int, float)) and math.isfinite(value) else "?"
