"""The ``pushctl`` entry point: one Typer app with a sub-command per package.

Examples::

    pushctl shape show U --out U.png
    pushctl dataset build --shape U
    pushctl zoo train --model deep --dataset datasets/U.h5
    pushctl control run --task forward --shape U
"""

from __future__ import annotations

import typer

from pushctl import control_cmd, dataset_cmd, shape_cmd, zoo_cmd

app = typer.Typer(
    name="pushctl",
    help="Learn the pushing dynamics of 2D rigid bodies in PyBullet and push them with MPPI.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
app.add_typer(shape_cmd.app, name="shape")
app.add_typer(dataset_cmd.app, name="dataset")
app.add_typer(zoo_cmd.app, name="zoo")
app.add_typer(control_cmd.app, name="control")
app.command("reproduce", help="Reproduce the paper's Tables I-III (alias of `pushctl control bench`).")(
    control_cmd.bench_command)


def _print_version(value: bool) -> None:
    """``--version``: print the version and exit 0 (a parameter callback, so it runs before Typer asks for a
    command)."""
    if value:
        from pushdata import __version__

        typer.echo(f"pushctl {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True,
                                 callback=_print_version, expose_value=False),
) -> None:
    """Learn the pushing dynamics of 2D rigid bodies in PyBullet and push them with MPPI."""


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
