"""Checks of CLI options made before any work starts, each failing with one line (a ConfigError)."""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path

from pushdata.errors import ConfigError, unknown_name_message
from pushdata.figures import FIGURE_SUFFIXES
from pushdata.shapes.shape import MESH_SUFFIXES, MESH_UNITS

__all__ = [
    "FIGURE_SUFFIXES", "MAX_SEED", "UNITS_HELP", "check_output_file", "check_seed", "check_units", "mesh_options",
]

MAX_SEED = 2**63 - 1
UNITS_HELP = "Length unit of mesh files (m, cm or mm; CAD files are usually mm). JSON files give 'units' inside."


def check_output_file(path: Path, suffixes: Sequence[str], what: str) -> Path:
    """Refuse, before any work, an output the command could not write: wrong suffix, an existing folder or
    special file (``/dev/full``), or a parent that is a file or not writable. Creates nothing."""
    if path.suffix.lower() not in suffixes:
        listed = " or ".join([", ".join(suffixes[:-1]), suffixes[-1]] if len(suffixes) > 1 else list(suffixes))
        raise ConfigError(f"cannot write {what} to {str(path)!r}: use a file ending in {listed}.")
    if path.exists() and not path.is_file():
        raise ConfigError(f"cannot write {what} to {str(path)!r}: it exists and is not a regular file.")
    parent = next((p for p in path.absolute().parents if p.exists()), Path("/"))
    if not parent.is_dir():
        raise ConfigError(f"cannot write {str(path)!r}: {str(parent)!r} is a file, not a folder.")
    try:  # the only sure test: create (and at once delete) a file there; /proc, read-only mounts fail here
        with tempfile.TemporaryFile(dir=parent, prefix=".pushctl-probe-"):
            pass
    except OSError as exc:
        raise ConfigError(f"cannot write {str(path)!r}: the folder {str(parent)!r} is not writable "
                          f"({exc.strerror or exc}).") from exc
    return path


def check_seed(seed: int, option: str = "--seed") -> int:
    """A seed must be an integer in ``[0, 2**63 - 1]`` (it is stored in files and fed to SeedSequence)."""
    if not 0 <= seed <= MAX_SEED:
        raise ConfigError(f"{option} {seed} must be an integer in [0, 2**63 - 1].")
    return seed


def check_units(units: str | None) -> float | None:
    """The scale to metres of a ``--units`` value (``None`` when the option was not given)."""
    if units is None:
        return None
    if units not in MESH_UNITS:
        raise ConfigError("--units: " + unknown_name_message("unit", units, MESH_UNITS))
    return MESH_UNITS[units]


def mesh_options(spec: str, scale: float | None) -> dict[str, float]:
    """``{"scale": scale}`` for a mesh file when ``--units`` was given, else ``{}``."""
    if scale is None or Path(spec).suffix.lower() not in MESH_SUFFIXES:
        return {}
    return {"scale": scale}
