"""``pushctl dataset``: build, inspect, validate, upgrade and export pushing datasets.

Examples::

    pushctl dataset build --shape U                       # 200 x 10 pushes -> datasets/U.h5
    pushctl dataset build --shape my_part.json --trajectories 50 --workers 2 --out data/part.h5
    pushctl dataset build --shape part.stl --units mm --trajectories 50   # a CAD mesh in millimetres
    pushctl dataset info datasets/U.h5
    pushctl dataset plot datasets/U.h5 --out coverage.png
    pushctl dataset validate datasets/U.h5
    pushctl dataset upgrade old.h5 --out new.h5
    pushctl dataset build --shape U --shape L --trajectories 5000 --shard-size 500 --backend ray --out data/
    pushctl dataset merge data/U --out U_all.h5
    pushctl dataset build --shape shapes/family --trajectories 20 --out family.h5   # one multi-shape file
    pushctl dataset merge data/family --multi-shape --out family.h5
    pushctl dataset export datasets/U.h5 --to minari --id pushctl/U-v0   # pip install 'pushctl[minari]'
"""

from __future__ import annotations

import json
import math
import os
import shlex
import sys
from pathlib import Path
from typing import Any

import typer

from pushctl._checks import UNITS_HELP, check_units, mesh_options
from pushctl._errors import user_errors
from pushctl._progress import progress_bar
from pushctl._tables import print_fields
from pushdata.collect.trajectory import CollectConfig
from pushdata.errors import ConfigError, DatasetError
from pushdata.format.loader import load
from pushdata.shapes import get_shape

app = typer.Typer(help="Build, inspect and validate pushing datasets.", no_args_is_help=True)

_SHAPE_FILE_SUFFIXES = {".json", ".stl", ".obj", ".ply"}
_ALLOW_INCOMPLETE_HELP = "Accept a shard folder without a manifest (an interrupted build) as what it holds."


@app.command("build")
@user_errors
def build_command(
    shape: list[str] = typer.Option(..., "--shape", "-s", help="Built-in name (U, L, M), a .json or mesh file, "
                                    "or a folder of them; repeat for several shapes."),
    trajectories: int = typer.Option(200, help="Number of trajectories per shape (the paper: 200)."),
    steps: int = typer.Option(10, help="Pushes per trajectory (the paper: 10)."),
    seed: int = typer.Option(0, help="Seed; the same seed gives the same data for any backend and --workers."),
    workers: int = typer.Option(min(2, os.cpu_count() or 1), help="Worker processes (or Ray actors)."),
    out: Path = typer.Option(None, "--out", "-o", help="Output .h5 file, or a folder for shards / several "
                             "shapes (default: datasets/<shape>.h5)."),
    shard_size: int = typer.Option(None, help="Trajectories per shard; with a folder --out, the shards stay."),
    backend: str = typer.Option("local", help="'local' (multiprocessing) or 'ray'."),
    address: str = typer.Option(None, help="Ray cluster address (default: start a local Ray)."),
    overwrite: bool = typer.Option(False, help="Replace an existing output file."),
    units: str = typer.Option(None, help=UNITS_HELP),
) -> None:
    """Collect random pushes in PyBullet with the Panda and write HDF5 datasets.

    Interrupted builds resume: run the same command again and only the missing shards are collected.
    """
    from pushdata.collect.build import build_dataset
    from pushdata.sim.config import SimConfig

    config = CollectConfig(trajectories=trajectories, steps=steps, seed=seed, workers=workers)  # cheap checks first
    if shard_size is not None and shard_size < 1:
        raise ConfigError(f"--shard-size {shard_size} must be at least 1 (leave it out for one .h5 file).")
    scale = check_units(units)
    specs = _expand_shape_specs(shape)
    if scale is not None and not any(mesh_options(spec, scale) for spec in specs):
        raise ConfigError(f"--units {units} applies to mesh files, and no --shape is one (a JSON shape file "
                          "gives 'units' inside, built-in shapes are in metres).")
    shapes = [get_shape(spec, **mesh_options(spec, scale)) for spec in specs]
    command = "pushctl " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else ""
    multi_file = len(shapes) > 1 and out is not None and out.suffix == ".h5" and shard_size is None
    if multi_file and out is not None and out.exists() and not overwrite:  # before minutes of collection
        raise DatasetError(f"{str(out)!r} already exists; choose another --out or pass --overwrite.")
    parts = out.with_name(f".{out.name}.parts") if multi_file and out is not None else None
    for resolved in shapes:
        target = (parts / f"{resolved.name}.h5" if parts is not None
                  else _target(out, resolved.name, several=len(shapes) > 1, sharded=shard_size is not None))
        failed = 0
        with progress_bar(f"pushing {resolved.name}") as bar:
            def on_start(left: int, target: Path = target) -> None:
                if left < trajectories:
                    typer.echo(f"resuming {target}: {trajectories - left} of {trajectories} trajectories are "
                               f"already on disk, {left} to collect", err=True)
                if left:
                    bar.start(left)

            def on_trajectory(record: object) -> None:
                nonlocal failed
                failed += getattr(record, "status", "ok") != "ok"
                bar.advance(info=f"failed {failed}")

            path = build_dataset(resolved, target, config, SimConfig(), shard_size=shard_size, backend=backend,
                                 address=address, progress=on_trajectory, on_start=on_start, command=command,
                                 overwrite=overwrite)
        ds = load(path, validate=False)
        typer.echo(f"wrote {path}: {ds.n_trajectories} trajectories, {ds.n_transitions} transitions, "
                   f"{ds.n_failed} ended early by a simulator failure")
    if parts is not None and out is not None:  # several shapes into one .h5: one multi-shape file (schema 1.1)
        import shutil

        from pushdata.format.merge import merge_datasets

        merged = merge_datasets([parts / f"{s.name}.h5" for s in shapes], out, overwrite=overwrite,
                                multi_shape=True, seed=seed, collect_config=config.to_dict(), command=command)
        shutil.rmtree(parts)
        ds = load(merged, validate=False)
        typer.echo(f"wrote {merged}: {len(ds.shapes)} shapes, {ds.n_trajectories} trajectories, "
                   f"{ds.n_transitions} transitions (one multi-shape file)")


def _expand_shape_specs(specs: list[str]) -> list[str]:
    """A folder stands for every .json and mesh file inside it."""
    expanded = []
    for spec in specs:
        path = Path(spec)
        if path.is_dir():
            found = sorted(str(p) for p in path.iterdir() if p.suffix.lower() in _SHAPE_FILE_SUFFIXES)
            if not found:
                raise ConfigError(f"--shape {spec!r} is a folder without shape files "
                                  f"({', '.join(sorted(_SHAPE_FILE_SUFFIXES))}); nothing to build.")
            expanded += found
        else:
            expanded.append(spec)
    return expanded


def _target(out: Path | None, shape_name: str, *, several: bool, sharded: bool) -> Path:
    if out is None:
        return Path("datasets") / (shape_name if sharded else f"{shape_name}.h5")
    if several or (out.suffix != ".h5" and not sharded):
        return out / (shape_name if sharded else f"{shape_name}.h5")
    return out


@app.command("info")
@user_errors
def info_command(
    path: Path = typer.Argument(..., help="A dataset file."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
    allow_incomplete: bool = typer.Option(False, help=_ALLOW_INCOMPLETE_HELP),
) -> None:
    """Print a readable summary of a dataset file."""
    summary = load(path, allow_incomplete=allow_incomplete).summary()
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
        return
    print_fields(_info_fields(summary))


def _info_fields(summary: dict[str, Any]) -> list[tuple[str, str]]:
    """The summary as labelled, rounded values with units (``--json`` keeps the raw numbers)."""
    left = dict(summary)
    take = left.pop
    fields = [("file", str(take("path", "-")))]
    if "file_size_bytes" in left:
        fields.append(("size", f"{take('file_size_bytes') / 1e6:.2f} MB"))
    written = [f"schema {take('schema_version', '?')}"]
    if left.get("package_version"):
        written.append(f"pushctl {take('package_version')}")
    if left.get("created"):
        written.append(f"on {take('created')}")
    fields.append(("written", ", ".join(written)))
    if "shape" in left:
        shape = f"{take('shape')}"
        if "n_perimeter" in left:
            shape += f": {take('n_perimeter')} perimeter points"
            if "reachable_points" in left:
                shape += f" ({take('reachable_points')} reachable)"
        if "n_cloud" in left:
            shape += f", {take('n_cloud')} cloud points"
        fields.append(("shape", shape))
    if "trajectories" in left:
        failed = take("failed_trajectories", None) or {}
        early = (f"{sum(failed.values())} ended early: "
                 + ", ".join(f"{reason} {count}" for reason, count in sorted(failed.items()))
                 if failed else "none ended early")
        fields.append(("trajectories", f"{take('trajectories')} ({early})"))
    if "transitions" in left:
        fields.append(("transitions", f"{take('transitions')}"))
    if "seed" in left:
        fields.append(("seed", f"{take('seed')}"))
    if "command" in left:
        fields.append(("built with", take("command") or "-"))
    if "mean_displacement_m" in left:
        fields.append(("mean displacement", f"{take('mean_displacement_m') * 1e3:.1f} mm per push"))
    if "mean_rotation_rad" in left:
        fields.append(("mean rotation", f"{math.degrees(take('mean_rotation_rad')):.1f} deg per push"))
    for key, value in left.items():  # keys this code does not know yet
        fields.append((key.replace("_", " "), f"{value:.4g}" if isinstance(value, float) else str(value)))
    return fields


@app.command("plot")
@user_errors
def plot_command(
    path: Path = typer.Argument(..., help="A dataset file or shard folder."),
    out: Path = typer.Option(Path("coverage.png"), "--out", "-o", help="The figure (.png, .pdf or .svg)."),
) -> None:
    """Draw what a dataset covers: push points on the outline, phi and l, start poses, motion per push."""
    from pushctl._checks import FIGURE_SUFFIXES, check_output_file
    from pushdata.coverage import plot_coverage

    check_output_file(out, FIGURE_SUFFIXES, "the coverage figure")
    figure = plot_coverage(load(path))
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    typer.echo(f"wrote {out}")


@app.command("validate")
@user_errors
def validate_command(
    path: Path = typer.Argument(..., help="A dataset file or shard folder."),
    allow_incomplete: bool = typer.Option(False, help=_ALLOW_INCOMPLETE_HELP),
) -> None:
    """Check a dataset's schema version, shapes, dtypes, finiteness and bounds, and a shard folder against its
    manifest (SHA-256 of every shard); exit 1 if invalid."""
    ds = load(path, validate=False, allow_incomplete=allow_incomplete)
    problems = ds.validation_problems()
    if problems:
        for problem in problems:
            typer.echo(f"INVALID: {problem}", err=True)
        raise typer.Exit(1)
    typer.echo(f"{path}: valid pushdata {ds.schema_version} file ({ds.n_trajectories} trajectories, "
               f"{ds.n_transitions} transitions)")


@app.command("upgrade")
@user_errors
def upgrade_command(
    path: Path = typer.Argument(..., help="A file written with an older schema."),
    out: Path = typer.Option(None, "--out", "-o", help="New file (default: <stem>.v1.h5 beside it)."),
    overwrite: bool = typer.Option(False, help="Replace an existing output file."),
) -> None:
    """Convert an old-schema dataset to the current schema (the old file is kept)."""
    from pushdata.format.migrate import upgrade_file

    new = upgrade_file(path, out, overwrite=overwrite)
    typer.echo(f"wrote {new}")


@app.command("merge")
@user_errors
def merge_command(
    inputs: list[Path] = typer.Argument(..., help="Dataset files and/or shard folders of one shape."),
    out: Path = typer.Option(..., "--out", "-o", help="The merged .h5 file."),
    overwrite: bool = typer.Option(False, help="Replace an existing output file."),
    allow_incomplete: bool = typer.Option(False, help=_ALLOW_INCOMPLETE_HELP),
    multi_shape: bool = typer.Option(False, help="Join datasets of different shapes into one multi-shape file "
                                     "(schema 1.1; a folder stands for its .h5 files)."),
) -> None:
    """Join datasets or shards of the same shape, schema and simulator settings into one file."""
    from pushdata.format.merge import merge_datasets

    path = merge_datasets(inputs, out, overwrite=overwrite, allow_incomplete=allow_incomplete,
                          multi_shape=multi_shape)
    ds = load(path)
    typer.echo(f"wrote {path}: {ds.n_trajectories} trajectories, {ds.n_transitions} transitions")


_EXPORT_FORMATS = ("minari",)


@app.command("export")
@user_errors
def export_command(
    path: Path = typer.Argument(..., help="A dataset file or shard folder (of one shape)."),
    to: str = typer.Option(..., "--to", help="The target format: minari."),
    dataset_id: str = typer.Option(..., "--id", help="The Minari dataset id, '(namespace/)name-v<N>'."),
    overwrite: bool = typer.Option(False, help="Replace a local Minari dataset of that id."),
    author: str = typer.Option(None, help="Author stored in the Minari metadata."),
) -> None:
    """Write a dataset in another library's format: Minari (one episode per trajectory, into Minari's dataset
    root, $MINARI_DATASETS_PATH or ~/.minari/datasets; then minari.load_dataset(ID))."""
    from pushdata.errors import unknown_name_message

    if to not in _EXPORT_FORMATS:
        raise ConfigError(unknown_name_message("export format", to, _EXPORT_FORMATS))
    from pushdata.format.minari_export import export_minari

    ds = load(path)
    written = export_minari(ds, dataset_id, overwrite=overwrite, author=author)
    episodes = sum(1 for part in ds.shards for lo, hi in zip(part.state_offsets[:-1], part.state_offsets[1:])
                   if hi - lo > 1)  # trajectories with at least one push
    typer.echo(f"wrote Minari dataset {dataset_id!r} to {written}: {episodes} episodes, {ds.n_transitions} steps; "
               f"read it with minari.load_dataset({dataset_id!r})")
