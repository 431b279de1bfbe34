"""``pushctl shape``: inspect shapes.

Examples::

    pushctl shape list
    pushctl shape show U --out U.png
    pushctl shape show my_part.json --n-perimeter 64 --out my_part.png
"""

from __future__ import annotations

from pathlib import Path

import typer

from pushctl._errors import user_errors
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
) -> None:
    """Draw a shape with its clockwise-numbered perimeter points and outward normals."""
    options = {"n_perimeter": n_perimeter} if n_perimeter else {}
    resolved = get_shape(shape, **options)
    path = plot_shape(resolved, out or Path(f"{resolved.name}.png"))
    typer.echo(f"shape {resolved.name}: {resolved.n_perimeter} perimeter points "
               f"({int(resolved.reachable.sum())} reachable), wrote {path}")
