"""Checkpoint folders: ``model.safetensors`` + ``config.json`` (+ ``history.csv``, ``loss.png`` from training).

Loading never runs code from the files: the weights are read with safetensors (a header of tensor shapes
and raw bytes) and the description is plain JSON; ``pickle`` / ``torch.load`` are never used. A folder is
refused with :class:`~pushmodels.errors.CheckpointError` when a file is missing, unreadable, truncated or
inconsistent (the weights' SHA-256 is recorded in ``config.json``), when its format version is newer than
this code, when its shape's perimeter table differs from the one recorded at training time, or when the
caller expects another shape.

Every folder :func:`save_checkpoint` writes also gets ``README.md``, a model card in the Hugging Face style
(:mod:`pushmodels.cards`; :func:`write_model_card` writes it for an existing folder).

``config.json`` holds (keys): ``format``, ``format_version``, ``package_version``, ``torch_version``,
``created``, ``model`` (name, config, n_parameters, input_layout, output), ``shape`` (``Shape.to_dict()``),
``perimeter_points_body`` and ``perimeter_normals_body`` (the table the model was trained with),
``normalization``, ``weights_sha256``, and from training ``train`` (``TrainConfig.to_dict()``), ``dataset``
(path, sha256, schema_version, sizes, seed), ``split`` (seed, validation trajectory ids, sizes), ``metrics``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import safetensors
import safetensors.torch
import torch

from pushdata import __version__ as _package_version
from pushdata.errors import ConfigError, PushctlError
from pushdata.shapes import Shape
from pushmodels._builder import build_model
from pushmodels.base import DynamicsModel
from pushmodels.cards import CARD_FILE, model_card
from pushmodels.errors import CheckpointError

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_VERSION",
    "WEIGHTS_FILE",
    "CONFIG_FILE",
    "HISTORY_FILE",
    "LOSS_PLOT_FILE",
    "CARD_FILE",
    "Checkpoint",
    "checkpoint_meta",
    "save_checkpoint",
    "load_checkpoint",
    "prepare_out_dir",
    "shapes_match",
    "write_model_card",
]

CHECKPOINT_FORMAT = "pushmodels.checkpoint"
CHECKPOINT_VERSION = "1.0.0"
"""Version of the checkpoint layout (independent of the package version); a newer major is refused."""
WEIGHTS_FILE = "model.safetensors"
CONFIG_FILE = "config.json"
HISTORY_FILE = "history.csv"
LOSS_PLOT_FILE = "loss.png"
_TABLE_ATOL = 1e-9
MAX_CONFIG_BYTES = 64_000_000
"""Largest ``config.json`` read (the zoo's are about 100 kB)."""
MAX_HEADER_BYTES = 1_000_000
"""Largest safetensors header read (names, dtypes and shapes of the tensors; a few kB for the zoo)."""
MAX_CONFIG_INT = 100_000
"""Largest integer accepted in a checkpoint's architecture options (layer widths and the like)."""


@dataclass(frozen=True)
class Checkpoint:
    """A loaded checkpoint.

    Attributes:
        path: the folder.
        model: the :class:`DynamicsModel`, in eval mode, on the requested device.
        meta: the parsed ``config.json``.
    """

    path: Path
    model: DynamicsModel
    meta: dict[str, Any]

    @property
    def name(self) -> str:
        """The folder's name (the zoo uses ``"<model>-<shape>"``)."""
        return self.path.name

    @property
    def shape(self) -> Shape:
        """The shape the model was trained for."""
        return self.model.shape

    @property
    def metrics(self) -> dict[str, Any]:
        """Final training metrics (empty when the checkpoint was not written by the trainer)."""
        return dict(self.meta.get("metrics") or {})

    @property
    def validation_trajectories(self) -> list[int]:
        """Ids of the trajectories held out for validation during training."""
        return [int(i) for i in (self.meta.get("split") or {}).get("validation_trajectories", [])]


def checkpoint_meta(model: DynamicsModel, **sections: Any) -> dict[str, Any]:
    """The ``config.json`` content describing ``model``, plus extra top-level ``sections`` (train, metrics...)."""
    meta: dict[str, Any] = {
        "format": CHECKPOINT_FORMAT,
        "format_version": CHECKPOINT_VERSION,
        "package_version": _package_version,
        "torch_version": torch.__version__,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "model": {
            "name": model.model_name,
            "config": model.config(),
            "n_parameters": model.n_parameters(),
            "input_layout": model.input_layout(),
            "output": "body-frame displacement [dx_body, dy_body, dtheta], standardised; "
                      "x_t+1 = x_t (+) displacement",
        },
        "shape": model.shape.to_dict(),
        "perimeter_points_body": model.shape.perimeter_points_body.tolist(),
        "perimeter_normals_body": model.shape.perimeter_normals_body.tolist(),
        "normalization": model.normalization(),
    }
    meta.update(sections)
    return meta


def prepare_out_dir(out_dir: str | Path, *, overwrite: bool = False) -> Path:
    """Create ``out_dir`` for a new checkpoint; refuse a non-empty folder unless ``overwrite``.

    With ``overwrite`` only the checkpoint's own files are replaced; other files in the folder are left.
    """
    out = check_out_dir(out_dir, overwrite=overwrite)
    out.mkdir(parents=True, exist_ok=True)
    return out


def check_out_dir(out_dir: str | Path, *, overwrite: bool = False) -> Path:
    """Raise :class:`CheckpointError` unless ``out_dir`` may receive a new checkpoint; creates nothing."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise CheckpointError(f"{str(out)!r} exists and is not a folder; choose another output folder.")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise CheckpointError(f"output folder {str(out)!r} is not empty; choose another one or pass --overwrite.")
    return out


def save_checkpoint(
    model: DynamicsModel,
    out_dir: str | Path,
    meta: dict[str, Any],
    *,
    extra_files: dict[str, bytes] | None = None,
    overwrite: bool = False,
) -> Path:
    """Write a checkpoint folder: weights, ``extra_files`` (e.g. history.csv, loss.png), the model card
    ``README.md``, then ``config.json``.

    Every file is first written under a temporary name; only then is the old ``config.json`` removed and
    the new files moved into place, ``config.json`` last. A folder with a ``config.json`` is therefore
    always complete and consistent, and a failure while writing leaves an existing checkpoint untouched.

    Args:
        model: the model to save (its buffers hold the shape tables and the normalisation).
        out_dir: the checkpoint folder.
        meta: the ``config.json`` content, usually from :func:`checkpoint_meta`.
        extra_files: more files to write, name -> bytes.
        overwrite: allow a non-empty folder (see :func:`prepare_out_dir`).

    Returns:
        The folder.
    """
    out = prepare_out_dir(out_dir, overwrite=overwrite)
    tensors = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    # one metadata key only: safetensors writes a map, whose order would make the bytes vary
    weights = safetensors.torch.save(tensors, metadata={"format": CHECKPOINT_FORMAT})
    meta = dict(meta, weights_sha256=hashlib.sha256(weights).hexdigest())
    try:
        text = json.dumps(_finite(meta), indent=2, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint description is not plain JSON ({exc}).") from exc
    card = model_card(json.loads(text), name=out.resolve().name).encode()
    files = {WEIGHTS_FILE: weights, **(extra_files or {}), CARD_FILE: card, CONFIG_FILE: (text + "\n").encode()}
    staged = {name: _stage(out / name, data) for name, data in files.items()}  # the slow part, nothing replaced
    (out / CONFIG_FILE).unlink(missing_ok=True)  # from here until the last rename the folder reads as incomplete
    for name, tmp in staged.items():  # CONFIG_FILE is last: a folder with a config.json is complete
        os.replace(tmp, out / name)
    return out


def load_checkpoint(
    path: str | Path, *, expect_shape: Shape | None = None, device: str | torch.device | None = None
) -> Checkpoint:
    """Load a checkpoint folder safely (safetensors + JSON only).

    Args:
        path: the checkpoint folder (or its ``config.json``).
        expect_shape: refuse the checkpoint unless it was trained for this shape (same polygon, perimeter
            table and cloud).
        device: where to put the model (default CPU).

    Raises:
        CheckpointError: missing/corrupt/truncated files, a newer format, inconsistent tables, another shape.
    """
    folder = Path(path)
    if folder.name == CONFIG_FILE:
        folder = folder.parent
    if not folder.is_dir():
        raise CheckpointError(f"no checkpoint folder at {str(folder)!r}; expected a folder with "
                              f"{WEIGHTS_FILE} and {CONFIG_FILE} (written by `pushctl zoo train`).")
    meta = _read_meta(folder)
    shape = _read_shape(folder, meta)
    if expect_shape is not None and not shapes_match(shape, expect_shape):
        raise CheckpointError(
            f"checkpoint {str(folder)!r} was trained for shape {shape.name!r} ({shape.n_perimeter} perimeter "
            f"points), not for {expect_shape.name!r} ({expect_shape.n_perimeter} points) with its geometry and "
            "perimeter table; train a model for this shape or pick a matching checkpoint."
        )
    model_info = meta["model"]
    try:
        options = model_info.get("config") or {}
        if not isinstance(options, dict):
            raise ConfigError(f"'model.config' must be an object, got {type(options).__name__}")
        _check_sizes(options)
        model = build_model(str(model_info["name"]), shape, **options)
    except (ConfigError, TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {str(folder)!r}: cannot build its model ({exc}).") from exc
    _load_weights(folder, meta, model)
    return Checkpoint(folder, model.to(device or "cpu").eval(), meta)


def write_model_card(folder: str | Path) -> Path:
    """(Re)write the model card ``README.md`` of checkpoint ``folder`` from its ``config.json``.

    No other file of the folder is read as weights or changed (the zoo's cards are made this way).

    Raises:
        CheckpointError: the folder has no readable pushmodels ``config.json``.
    """
    folder = Path(folder)
    meta = _read_meta(folder)
    path = folder / CARD_FILE
    path.write_text(model_card(meta, name=folder.resolve().name), encoding="utf-8")
    return path


# ---------------------------------------------------------------------- helpers
def _read_meta(folder: Path) -> dict[str, Any]:
    config = folder / CONFIG_FILE
    if not config.is_file():
        raise CheckpointError(f"checkpoint {str(folder)!r} has no {CONFIG_FILE}; it is incomplete (training was "
                              "interrupted?) or not a checkpoint folder.")
    if config.stat().st_size > MAX_CONFIG_BYTES:
        raise CheckpointError(f"checkpoint {str(folder)!r}: {CONFIG_FILE} is {config.stat().st_size / 1e6:.0f} MB, "
                              f"more than the limit of {MAX_CONFIG_BYTES / 1e6:.0f} MB.")
    try:
        meta = json.loads(config.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise CheckpointError(f"checkpoint {str(folder)!r}: {CONFIG_FILE} is not valid JSON "
                              f"({type(exc).__name__}: {exc}).") from exc
    if not isinstance(meta, dict) or meta.get("format") != CHECKPOINT_FORMAT:
        found = meta.get("format") if isinstance(meta, dict) else type(meta).__name__
        raise CheckpointError(f"checkpoint {str(folder)!r}: {CONFIG_FILE} is not a pushmodels checkpoint "
                              f"(format {found!r}, expected {CHECKPOINT_FORMAT!r}).")
    version = str(meta.get("format_version", ""))
    major = version.split(".")[0]
    if not major.isdigit():
        raise CheckpointError(f"checkpoint {str(folder)!r}: bad format_version {version!r}.")
    if int(major) > int(CHECKPOINT_VERSION.split(".")[0]):
        raise CheckpointError(f"checkpoint {str(folder)!r} has format {version}, newer than this pushctl reads "
                              f"({CHECKPOINT_VERSION}); upgrade pushctl (pip install -U pushctl).")
    for key in ("model", "shape", "perimeter_points_body", "weights_sha256"):
        if key not in meta:
            raise CheckpointError(f"checkpoint {str(folder)!r}: {CONFIG_FILE} lacks the {key!r} entry.")
    if not isinstance(meta["model"], dict) or "name" not in meta["model"]:
        raise CheckpointError(f"checkpoint {str(folder)!r}: {CONFIG_FILE} 'model' must name the architecture.")
    return meta


def _read_shape(folder: Path, meta: dict[str, Any]) -> Shape:
    try:
        shape = Shape.from_dict(meta["shape"])
    except (PushctlError, TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {str(folder)!r}: bad shape description ({exc}).") from exc
    try:
        table = np.asarray(meta["perimeter_points_body"], dtype=float)
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {str(folder)!r}: bad perimeter table ({exc}).") from exc
    if table.shape != shape.perimeter_points_body.shape or not np.allclose(
        table, shape.perimeter_points_body, atol=_TABLE_ATOL
    ):
        raise CheckpointError(
            f"checkpoint {str(folder)!r}: its perimeter table ({table.shape[0]} points) differs from the one "
            f"pushdata builds for shape {shape.name!r} now; the point indices p would mean other points. "
            "Retrain the model with this version of pushctl."
        )
    return shape


def shapes_match(a: Shape, b: Shape) -> bool:
    """Whether a model trained for shape ``a`` may be used for ``b``: same perimeter table, polygon and cloud."""
    return a.n_perimeter == b.n_perimeter and a.same_geometry(b)


def _load_weights(folder: Path, meta: dict[str, Any], model: DynamicsModel) -> None:
    weights_path = folder / WEIGHTS_FILE
    if not weights_path.is_file():
        raise CheckpointError(f"checkpoint {str(folder)!r} has no {WEIGHTS_FILE}; the folder is incomplete.")
    expected = model.state_dict()
    _check_weights_header(folder, weights_path, expected)  # sizes and dtypes, before the bytes are read
    data = weights_path.read_bytes()
    try:
        tensors = safetensors.torch.load(data)
    except Exception as exc:  # safetensors raises SafetensorError, or others on bad headers
        raise CheckpointError(f"checkpoint {str(folder)!r}: {WEIGHTS_FILE} is truncated or corrupt "
                              f"({type(exc).__name__}: {exc}).") from exc
    if hashlib.sha256(data).hexdigest() != meta["weights_sha256"]:
        raise CheckpointError(f"checkpoint {str(folder)!r}: {WEIGHTS_FILE} does not match {CONFIG_FILE} "
                              "(SHA-256 differs); the weights were replaced or damaged.")
    missing, unexpected = sorted(set(expected) - set(tensors)), sorted(set(tensors) - set(expected))
    bad = [k for k in expected if k in tensors and tuple(tensors[k].shape) != tuple(expected[k].shape)]
    if missing or unexpected or bad:
        raise CheckpointError(f"checkpoint {str(folder)!r}: weights do not fit model {model.model_name!r} "
                              f"(missing {missing[:3]}, unexpected {unexpected[:3]}, wrong size {bad[:3]}).")
    not_finite = [k for k, v in tensors.items() if v.is_floating_point() and not bool(torch.isfinite(v).all())]
    if not_finite:
        raise CheckpointError(f"checkpoint {str(folder)!r}: {WEIGHTS_FILE} holds NaN or infinite values in "
                              f"{not_finite[:3]}; the training diverged or the file was damaged. Retrain it.")
    flat = [k for k in ("input_std", "output_std") if k in tensors and bool((tensors[k] <= 0).any())]
    if flat:
        raise CheckpointError(f"checkpoint {str(folder)!r}: its normalisation {flat} has a zero or negative "
                              "standard deviation, so predictions would divide by zero. Retrain it.")
    model.load_state_dict(tensors, strict=True)
    stored = model.perimeter_points_body.double().cpu().numpy()
    if not np.allclose(stored, model.shape.perimeter_points_body, atol=1e-6):
        raise CheckpointError(f"checkpoint {str(folder)!r}: the perimeter table in {WEIGHTS_FILE} differs from "
                              f"the one in {CONFIG_FILE}.")


_DTYPE_NAMES = {torch.float32: "F32", torch.float64: "F64", torch.float16: "F16", torch.bfloat16: "BF16",
                torch.int64: "I64", torch.int32: "I32", torch.uint8: "U8", torch.bool: "BOOL"}
_READABLE_DTYPES = {"F32": "float32", "F64": "float64", "F16": "float16", "BF16": "bfloat16"}


def _check_sizes(options: dict[str, Any]) -> None:
    """Refuse architecture options holding integers beyond :data:`MAX_CONFIG_INT` (before any allocation)."""
    values = [v for v in options.values() if not isinstance(v, (list, tuple))]
    values += [x for v in options.values() if isinstance(v, (list, tuple)) for x in v]
    for value in values:
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) > MAX_CONFIG_INT:
            raise ConfigError(f"architecture option {value} is beyond the limit of {MAX_CONFIG_INT}")


def _check_weights_header(folder: Path, path: Path, expected: dict[str, torch.Tensor]) -> None:
    """Read only the safetensors header and check it against the model: file size, header size, dtypes.

    The file must be exactly the header plus the model's tensors; a 30 GB (sparse) file is refused without
    reading it, and weights in another precision get a message that says so.
    """
    size = path.stat().st_size
    data_bytes = sum(t.numel() * t.element_size() for t in expected.values())
    where = f"checkpoint {str(folder)!r}: {WEIGHTS_FILE}"
    with open(path, "rb") as handle:
        head = handle.read(8)
        header_len = int.from_bytes(head, "little") if len(head) == 8 else -1
        if not 0 < header_len <= MAX_HEADER_BYTES or size > 8 + header_len + data_bytes:
            raise CheckpointError(f"{where} is truncated or corrupt: {size} bytes with a {header_len}-byte header, "
                                  f"but the model's weights take {data_bytes} bytes and headers are limited to "
                                  f"{MAX_HEADER_BYTES} bytes (nothing was read).")
        try:
            header = json.loads(handle.read(header_len))
        except (ValueError, RecursionError) as exc:
            raise CheckpointError(f"{where} is truncated or corrupt (unreadable header, {type(exc).__name__}).") \
                from exc
    if not isinstance(header, dict):
        raise CheckpointError(f"{where} is truncated or corrupt (its header is not a JSON object).")
    for name, tensor in expected.items():
        entry = header.get(name)
        want = _DTYPE_NAMES.get(tensor.dtype)
        if isinstance(entry, dict) and want is not None and entry.get("dtype") != want:
            found = entry.get("dtype")
            raise CheckpointError(
                f"{where} stores {name!r} as {_READABLE_DTYPES.get(str(found), found)}, but the model needs "
                f"{_READABLE_DTYPES.get(want, want)}; convert the weights back (e.g. model.float()) or retrain."
            )


def _stage(path: Path, data: bytes) -> Path:
    """Write ``data`` durably beside ``path`` under a temporary name; return that name."""
    tmp = path.with_name(f".{path.name}.partial")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    return tmp


def _finite(value: Any) -> Any:
    """JSON-safe copy: numpy scalars/arrays to Python, NaN/inf to None."""
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, np.ndarray):
        return _finite(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
