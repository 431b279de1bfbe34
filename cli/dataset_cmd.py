"""``pushctl dataset``: build, inspect, validate and upgrade pushing datasets.

Examples::

    pushctl dataset build --shape U                       # 200 x 10 pushes -> datasets/U.h5
    pushctl dataset build --shape my_part.json --trajectories 50 --workers 2 --out data/part.h5
    pushctl dataset info datasets/U.h5
    pushctl dataset validate datasets/U.h5
    pushctl dataset upgrade old.h5 --out new.h5
"""

from __future__ import annotations

import json
import os
import shlex
import sys
from pathlib import Path

import typer

from pushctl._errors import user_errors
from pushctl._progress import progress_bar
from pushdata.collect import CollectConfig, build_dataset
from pushdata.io import load
from pushdata.shapes import get_shape
from pushdata.validate import validation_problems

app = typer.Typer(help="Build, inspect and validate pushing datasets.", no_args_is_help=True)


@app.command("build")
@user_errors
def build_command(
    shape: str = typer.Option(..., "--shape", "-s", help="Built-in name (U, L, M), a .json or a mesh file."),
    trajectories: int = typer.Option(200, help="Number of trajectories (the paper: 200)."),
    steps: int = typer.Option(10, help="Pushes per trajectory (the paper: 10)."),
    seed: int = typer.Option(0, help="Seed; the same seed gives the same data for any --workers."),
    workers: int = typer.Option(min(2, os.cpu_count() or 1), help="Local worker processes."),
    out: Path = typer.Option(None, "--out", "-o", help="Output file (default: datasets/<shape>.h5)."),
    overwrite: bool = typer.Option(False, help="Replace an existing output file."),
) -> None:
    """Collect random pushes of SHAPE in PyBullet with the Panda and write one HDF5 dataset."""
    from pushdata.config import SimConfig

    resolved = get_shape(shape)
    config = CollectConfig(trajectories=trajectories, steps=steps, seed=seed, workers=workers)
    target = out or Path("datasets") / f"{resolved.name}.h5"
    command = "pushctl " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else ""
    failed = 0
    with progress_bar(f"pushing {resolved.name}", trajectories) as advance:
        def on_trajectory(record: object) -> None:
            nonlocal failed
            failed += getattr(record, "status", "ok") != "ok"
            advance(info=f"failed {failed}")

        path = build_dataset(resolved, target, config, SimConfig(), progress=on_trajectory,
                             command=command, overwrite=overwrite)
    ds = load(path)
    typer.echo(f"wrote {path}: {ds.n_trajectories} trajectories, {ds.n_transitions} transitions, "
               f"{ds.n_failed} ended early by a simulator failure")


@app.command("info")
@user_errors
def info_command(
    path: Path = typer.Argument(..., help="A dataset file."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
) -> None:
    """Print a readable summary of a dataset file."""
    summary = load(path).summary()
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
        return
    for key, value in summary.items():
        typer.echo(f"{key:>22}: {value}")


@app.command("validate")
@user_errors
def validate_command(path: Path = typer.Argument(..., help="A dataset file.")) -> None:
    """Check a dataset's schema version, shapes, dtypes, finiteness and bounds; exit 1 if invalid."""
    ds = load(path, validate=False)
    problems = validation_problems(ds)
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
    from pushdata.migrate import upgrade_file

    new = upgrade_file(path, out, overwrite=overwrite)
    typer.echo(f"wrote {new}")
