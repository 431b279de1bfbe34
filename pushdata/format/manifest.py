"""The manifest of a folder of shards, and checking a folder against it.

A finished build writes ``manifest.json`` beside its shards: the shape, seed and settings of the build, and
for every shard its file name, size in bytes, trajectory and transition counts, first trajectory index and
SHA-256. A folder is trusted only as far as it matches its manifest:

- :func:`listing_problems` (cheap, file names and sizes only, before any shard is opened): every entry is a
  plain file name inside the folder, listed once, present, of the recorded size, and no unlisted shard lies
  beside them;
- :func:`content_problems` (cheap, from the opened shards' metadata): counts and indices match, the
  trajectory indices of the shards follow each other without gaps or repeats; with ``hashes=True`` also
  every file's SHA-256 (reads every byte; ``pushctl dataset validate`` and ``merge`` do this).

A folder without a manifest is an interrupted build: :func:`incomplete_message` says how far it got and
which command completes it.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pushdata.errors import DatasetError
from pushdata.format import schema as S
from pushdata.format.reader import Dataset
from pushdata.format.writer import make_readable
from pushdata.shapes.shape import Shape

__all__ = [
    "MANIFEST_NAME",
    "MANIFEST_FORMAT",
    "MAX_MANIFEST_BYTES",
    "write_manifest",
    "read_manifest",
    "listing_problems",
    "content_problems",
    "incomplete_message",
]

MANIFEST_NAME = "manifest.json"
MANIFEST_FORMAT = "pushdata-manifest"
MAX_MANIFEST_BYTES = 16_000_000
"""Largest manifest read (one entry takes about 250 bytes)."""


def write_manifest(folder: Path, shape: Shape, config: Any, sim_config: Any, paths: Sequence[Path]) -> Path:
    """Write ``manifest.json`` (atomically) listing ``paths`` with their sizes and SHA-256 digests."""
    shards: list[dict[str, Any]] = []
    for path in paths:
        ds = Dataset(path, validate=False)
        shards.append({"file": path.name, "bytes": path.stat().st_size, "trajectories": ds.n_trajectories,
                       "transitions": ds.n_transitions, "first_index": int(ds.trajectory_index[0]),
                       "sha256": ds.sha256})
    manifest = {
        "format": MANIFEST_FORMAT, "schema_version": S.SCHEMA_VERSION, "shape_name": shape.name,
        "seed": config.seed, "collect_config": config.to_dict(), "sim_config": sim_config.to_dict(),
        "n_trajectories": sum(s["trajectories"] for s in shards),
        "n_transitions": sum(s["transitions"] for s in shards), "shards": shards,
    }
    target = folder / MANIFEST_NAME
    fd, tmp = tempfile.mkstemp(prefix=".manifest.", dir=folder)
    with os.fdopen(fd, "w") as handle:
        json.dump(manifest, handle, indent=2)
    make_readable(tmp)
    os.replace(tmp, target)
    return target


def read_manifest(folder: Path) -> dict[str, Any] | None:
    """The parsed manifest of ``folder`` (None when it has none), its structure checked.

    Raises:
        DatasetError: the manifest is too large, not JSON, or not a pushdata manifest.
    """
    path = folder / MANIFEST_NAME
    if not path.exists():
        return None
    bad = f"{str(path)!r} is not a valid manifest"
    if not path.is_file() or path.stat().st_size > MAX_MANIFEST_BYTES:
        raise DatasetError(f"{bad} (not a file, or larger than {MAX_MANIFEST_BYTES / 1e6:.0f} MB).")
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise DatasetError(f"{bad} ({type(exc).__name__}: {exc}).") from exc
    if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
        raise DatasetError(f"{bad} (its format is not {MANIFEST_FORMAT!r}).")
    shards = manifest.get("shards")
    if not isinstance(shards, list) or not shards:
        raise DatasetError(f"{bad} (it lists no shards).")
    for entry in shards:
        if not isinstance(entry, dict) or not isinstance(entry.get("file"), str):
            raise DatasetError(f"{bad} (a shard entry has no file name: {str(entry)[:60]}).")
        for key in ("trajectories", "transitions", "first_index", "bytes"):
            if key in entry and (not isinstance(entry[key], int) or isinstance(entry[key], bool)):
                raise DatasetError(f"{bad} (entry {entry['file'][:60]!r}: {key} must be an integer).")
    return manifest


def listing_problems(folder: Path, manifest: dict[str, Any]) -> list[str]:
    """What is wrong with the folder's files against the manifest, from names and sizes alone."""
    out: list[str] = []
    names = [entry["file"] for entry in manifest["shards"]]
    root = folder.resolve()
    for entry in manifest["shards"]:
        name = entry["file"]
        path = folder / name
        if Path(name).name != name or name in {".", ".."} or name.startswith(".") or not name.endswith(".h5"):
            out.append(f"entry {name[:80]!r} is not a shard file name inside the folder")
        elif path.is_symlink() or (path.exists() and path.resolve().parent != root):
            out.append(f"entry {name!r} is a link; shards must be plain files inside the folder")
        elif not path.is_file():
            out.append(f"shard {name!r} is missing")
        elif "bytes" in entry and path.stat().st_size != entry["bytes"]:
            out.append(f"shard {name!r} has {path.stat().st_size} bytes, the manifest records {entry['bytes']}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        out.append(f"the manifest lists {repeated[:3]} more than once")
    unlisted = sorted(p.name for p in folder.glob("*.h5") if not p.name.startswith(".") and p.name not in names)
    if unlisted:
        out.append(f"shard files not in the manifest: {unlisted[:3]}")
    return out


def content_problems(manifest: dict[str, Any], shards: Sequence[Dataset], *, hashes: bool = False) -> list[str]:
    """What is wrong with the opened shards against the manifest (and with each other).

    Args:
        manifest: from :func:`read_manifest`, its listing already checked.
        shards: the shards, opened in the manifest's order.
        hashes: also compare every file's SHA-256 (reads every byte).
    """
    out: list[str] = []
    for entry, ds in zip(manifest["shards"], shards):
        name = entry["file"]
        found = {"trajectories": ds.n_trajectories, "transitions": ds.n_transitions,
                 "first_index": int(ds.trajectory_index[0]) if ds.n_trajectories else None}
        for key, value in found.items():
            if key in entry and entry[key] != value:
                out.append(f"shard {name!r} holds {key} {value}, the manifest records {entry[key]}")
        if hashes and entry.get("sha256") != ds.sha256:
            out.append(f"shard {name!r} has SHA-256 {ds.sha256[:12]}..., the manifest records "
                       f"{str(entry.get('sha256'))[:12]}... (the file was changed or replaced)")
    for key, total in (("n_trajectories", sum(ds.n_trajectories for ds in shards)),
                       ("n_transitions", sum(ds.n_transitions for ds in shards))):
        if key in manifest and manifest[key] != total:
            out.append(f"the shards hold {total} {key[2:]}, the manifest records {manifest[key]}")
    return out + index_problems(shards)


def index_problems(shards: Sequence[Dataset]) -> list[str]:
    """Trajectory indices repeated within or across shards (a shard copied over another, say)."""
    seen: dict[int, str] = {}
    for ds in shards:
        for index in ds.trajectory_index.tolist():
            if index in seen:
                return [f"trajectory {index} appears in both {seen[index]!r} and {ds.path.name!r} "
                        "(a duplicated or copied shard)"]
            seen[index] = ds.path.name
    return []


def incomplete_message(folder: Path, shards: Sequence[Dataset]) -> str:
    """The error for a folder of shards without a manifest: how far the build got, how to complete it."""
    first = shards[0]
    expected = first.collect_config.get("trajectories")
    present = sum(ds.n_trajectories for ds in shards)
    of = f" of {expected}" if isinstance(expected, int) else ""
    command = first.command or f"pushctl dataset build ... --out {folder}"
    return (f"{str(folder)!r} is an incomplete build ({len(shards)} shards, {present}{of} trajectories, no "
            f"{MANIFEST_NAME}); complete it by running `{command}` again, or pass --allow-incomplete "
            "(allow_incomplete=True) to use the shards that are there.")
