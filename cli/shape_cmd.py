"""``pushctl shape``: inspect shapes.

Examples::

    pushctl shape list
    pushctl shape show U --out U.png
    pushctl shape show my_part.json --n-perimeter 64 --out my_part.png
    pushctl shape show part.stl --units mm --out part.png     # CAD meshes are usually in millimetres
    pushctl shape random --count 200 --seed 0 --out shapes/       # procedural family, one JSON per shape
    pushctl shape random --count 10 --family star,letter --out shapes/
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from pushctl._checks import FIGURE_SUFFIXES, UNITS_HELP, check_output_file, check_units, mesh_options
from pushctl._errors import user_errors
from pushdata.errors import ConfigError
from pushdata.shapes import get_shape, list_shapes
from pushdata.shapes.plotting import plot_shape

app = typer.Typer(help="Inspect built-in and user shapes.", no_args_is_help=True)


@app.command("list")
@user_errors
def list_command() -> None:
    """List the built-in shapes with their size and perimeter table."""
    for name in list_shapes():
        shape = get_shape(name)
        typer.echo(f"{name}  {shape.extent[0]:.3f} x {shape.extent[1]:.3f} m, area {shape.area * 1e4:.1f} cm^2, "
                   f"{int(shape.reachable.sum())}/{shape.n_perimeter} reachable perimeter points")


@app.command("show")
@user_errors
def show_command(
    shape: str = typer.Argument(..., help="Built-in name (U, L, M), a .json vertex file or a mesh file."),
    out: Path = typer.Option(None, "--out", "-o", help="PNG to write (default: <shape>.png)."),
    n_perimeter: int = typer.Option(None, help="Number of perimeter points n_p (default: the shape's)."),
    units: str = typer.Option(None, help=UNITS_HELP),
) -> None:
    """Draw a shape with its clockwise-numbered perimeter points and outward normals."""
    scale = check_units(units)
    if scale is not None and not mesh_options(shape, scale):
        raise ConfigError(f"--units {units} applies to mesh files; {shape!r} is not one (a JSON shape file "
                          "gives 'units' inside, built-in shapes are in metres).")
    options: dict[str, Any] = {"n_perimeter": n_perimeter} if n_perimeter is not None else {}
    options.update(mesh_options(shape, scale))
    if out is not None:  # before the shape is read; the default name needs the shape's
        check_output_file(out, FIGURE_SUFFIXES, "a shape figure")
    resolved = get_shape(shape, **options)
    path = out if out is not None else check_output_file(Path(f"{resolved.name}.png"), FIGURE_SUFFIXES,
                                                         "a shape figure")
    plot_shape(resolved, path)
    typer.echo(f"shape {resolved.name}: {resolved.n_perimeter} perimeter points "
               f"({int(resolved.reachable.sum())} reachable), wrote {path}")


@app.command("random")
@user_errors
def random_command(
    count: int = typer.Option(..., help="How many shapes to generate."),
    seed: int = typer.Option(0, help="Seed: shape i comes from SeedSequence([seed, i])."),
    out: Path = typer.Option(..., "--out", "-o", help="Folder for the JSON shape files."),
    family: str = typer.Option(None, help="Comma-separated families (default: all of convex, star, letter, "
                                          "cam, bar, notched, in turn)."),
    overwrite: bool = typer.Option(False, help="Replace shape files that already exist."),
) -> None:
    """Generate seeded random pushable shapes (six families, 0.08-0.22 m across) as JSON shape files."""
    from pushdata.shapes.generate import random_shapes, write_shape_files

    families = [f.strip() for f in family.split(",") if f.strip()] if family else None
    shapes = random_shapes(count, seed, families=families)
    paths = write_shape_files(shapes, out, overwrite=overwrite)
    typer.echo(f"wrote {len(paths)} shapes to {out} (seed {seed}); draw one with `pushctl shape show {paths[0]}`")
