"""``pushctl zoo``: train, evaluate and compare dynamics models; list the pretrained zoo.

Examples::

    pushctl zoo models                                    # registered architectures
    pushctl zoo list                                      # pretrained checkpoints with their metrics
    pushctl zoo train --model deep --dataset datasets/U.h5          # -> checkpoints/deep-U/
    pushctl zoo eval deep-U                               # on its own held-out trajectories
    pushctl zoo eval checkpoints/deep-U --dataset other_U.h5
    pushctl zoo compare baseline-U deep-U --plot compare.png
    pushctl zoo train --model pointnet --dataset data/family            # one model for any shape
    pushctl zoo finetune pointnet-any --dataset my_part.h5 --out checkpoints/pointnet-my_part
"""

from __future__ import annotations

import json
from pathlib import Path

import typer

from pushctl._errors import user_errors
from pushctl._progress import progress_bar
from pushctl._tables import print_table
from pushctl.shape_general_cmd import finetune_command

app = typer.Typer(help="Train, evaluate and compare learned dynamics models.", no_args_is_help=True)
app.command("finetune")(user_errors(finetune_command))


@app.command("models")
@user_errors
def models_command() -> None:
    """List the registered model architectures."""
    import pushmodels

    rows = [(r["name"], r["n_parameters"], r["default_epochs"], r["summary"]) for r in pushmodels.describe_models()]
    print_table("models (parameters for the U shape)", ["name", "parameters", "epochs", "summary"], rows)


@app.command("list")
@user_errors
def list_command(as_json: bool = typer.Option(False, "--json", help="Print JSON records.")) -> None:
    """List the pretrained checkpoints shipped in the zoo, with their validation losses."""
    import pushmodels

    records = pushmodels.list_pretrained()
    if as_json:
        typer.echo(json.dumps(records, indent=2))
        return
    rows = [(r["name"], r.get("model"), r.get("shape"), r.get("n_parameters"), r.get("best_val_loss_mm"),
             r.get("epochs_run"), r.get("dataset_transitions")) for r in records]
    print_table("pretrained zoo", ["name", "model", "shape", "parameters", "val loss [mm/pt]", "epochs",
                                   "transitions"], rows)


@app.command("train")
@user_errors
def train_command(
    model: str = typer.Option("deep", help="Architecture: see `pushctl zoo models`."),
    dataset: Path = typer.Option(..., help="A dataset file or shard folder."),
    out: Path = typer.Option(None, "--out", "-o", help="Checkpoint folder (default: checkpoints/<model>-<shape>)."),
    epochs: int = typer.Option(None, help="Epochs (default: the model's, 200 for deep)."),
    batch_size: int = typer.Option(64),
    lr: float = typer.Option(None, help="Initial Adam learning rate (default: the model's, 1e-3 for deep, 3e-3 "
                             "for geo)."),
    val_fraction: float = typer.Option(0.2, help="Fraction of trajectories held out for validation."),
    split_seed: int = typer.Option(0, help="Seed of the train/validation split."),
    seed: int = typer.Option(0, help="Seed of initialisation, batch order and dropout."),
    early_stopping: int = typer.Option(None, help="Stop after this many epochs without improvement."),
    device: str = typer.Option("cpu", help="torch device, e.g. cpu or cuda."),
    overwrite: bool = typer.Option(False, help="Replace an existing checkpoint folder."),
    allow_incomplete: bool = typer.Option(False, help="Train on a shard folder without a manifest (an "
                                          "interrupted build)."),
    threads: int = typer.Option(None, help="torch CPU threads (default 1: faster for these small networks, "
                                "and on a shared CPU)."),
) -> None:
    """Train a dynamics model with the pose loss and write a checkpoint folder.

    A shape-general model (``--model pointnet``) trains on a folder of per-shape datasets instead.
    """
    import pushmodels
    from pushmodels._registry import get_model_entry

    if getattr(get_model_entry(model).builder, "shape_general", False):
        from pushctl.shape_general_cmd import train_shape_general

        train_shape_general(dataset, out, epochs, lr, seed, threads, overwrite)
        return
    from pushdata.format.loader import load
    from pushmodels.checkpoint import check_out_dir
    from pushmodels.devices import resolve_device

    config = pushmodels.TrainConfig(model=model, epochs=epochs, batch_size=batch_size, lr=lr,
                                    val_fraction=val_fraction, split_seed=split_seed, seed=seed,
                                    early_stopping=early_stopping, device=device,
                                    num_threads=threads if threads is not None else 1)
    resolve_device(device)  # before any folder or progress bar
    shape_name = load(dataset, validate=False, allow_incomplete=allow_incomplete).shape.name
    target = out or Path("checkpoints") / f"{model}-{shape_name}"
    check_out_dir(target, overwrite=overwrite)  # refuse before the progress bar starts
    with progress_bar(f"{model}-{shape_name}", total=config.resolved_epochs()) as bar:
        def on_epoch(stats: pushmodels.EpochStats) -> None:
            bar.advance(info=f"train {stats.train_loss_m * 1e3:.2f} mm  val {stats.val_loss_m * 1e3:.2f} mm  "
                             f"best {stats.best_val_loss_m * 1e3:.2f} mm  lr {stats.lr:.1e}")

        result = pushmodels.train(config, dataset, target, callback=on_epoch, overwrite=overwrite,
                                  allow_incomplete=allow_incomplete)
    metrics = result.metrics
    typer.echo(f"wrote {result.out_dir}: best validation loss {metrics['best_val_loss_m'] * 1e3:.2f} mm per point "
               f"after {metrics['epochs_run']} epochs in {metrics['train_time_s']:.1f} s")


def _report_rows(reports: list) -> list:  # type: ignore[type-arg]
    rows = []
    for report in reports:
        one, final, still = report.one_step, report.final, report.no_motion
        rows.append((Path(report.checkpoint).name, report.split, report.n_transitions,
                     one["point_error_mm"]["mean"], one["point_error_mm"]["p95"], one["position_error_mm"]["mean"],
                     one["rotation_error_deg"]["mean"], final["point_error_mm"]["mean"],
                     still["point_error_mm"]["mean"]))
    return rows


_REPORT_COLUMNS = ["name", "split", "transitions", "point mean [mm]", "point p95 [mm]", "position [mm]",
                   "rotation [deg]", "rollout end [mm]", "no-motion [mm]"]


@app.command("eval")
@user_errors
def eval_command(
    checkpoint: str = typer.Argument(..., help="A zoo name (deep-U) or a checkpoint folder."),
    dataset: Path = typer.Option(None, help="Evaluate on this dataset (default: the checkpoint's held-out split)."),
    as_json: bool = typer.Option(False, "--json", help="Print the full report as JSON."),
    plot: Path = typer.Option(None, help="Also plot predicted against simulated poses of 4 evaluated trajectories "
                              "(open-loop rollouts) to this .png/.pdf/.svg."),
    allow_incomplete: bool = typer.Option(False, help="Evaluate on a shard folder without a manifest (an "
                                          "interrupted build)."),
) -> None:
    """One-step and rolled-out errors of a checkpoint (mean and 95th percentile)."""
    import pushmodels
    from pushctl._checks import FIGURE_SUFFIXES, check_output_file

    plot_path = check_output_file(plot, FIGURE_SUFFIXES, "the rollout figure") if plot is not None else None
    loaded = pushmodels.resolve_checkpoint(checkpoint)
    opened = None
    if dataset is not None:  # a shape-general model is bound to the dataset's shape; others must match it
        from pushdata import load
        from pushmodels.binding import bind_to_shape, is_shape_general

        opened = load(dataset, allow_incomplete=allow_incomplete)
        if is_shape_general(loaded):
            loaded = bind_to_shape(loaded, opened.shape)
    report = pushmodels.evaluate(loaded, opened)
    if plot_path is not None:
        from pushmodels.evaluate import rollouts
        from pushmodels.rollout_plot import plot_rollouts

        plot_path.parent.mkdir(parents=True, exist_ok=True)
        plot_rollouts(rollouts(loaded, opened, count=4), loaded.shape,
                      title=f"{loaded.name}: open-loop prediction from the start pose with the recorded pushes "
                            f"({report.split} trajectories)").savefig(plot_path, dpi=110)
    if as_json:
        typer.echo(json.dumps(report.to_dict(), indent=2))
    else:
        print_table(f"{checkpoint} on {report.dataset}", _REPORT_COLUMNS, _report_rows([report]))
    if plot_path is not None:
        typer.echo(f"wrote {plot_path}", err=as_json)


@app.command("compare")
@user_errors
def compare_command(
    checkpoints: list[str] = typer.Argument(..., help="Zoo names or checkpoint folders."),
    dataset: Path = typer.Option(None, help="One dataset for all (default: each one's held-out split)."),
    plot: Path = typer.Option(None, help="Also write the comparison figure (.png) here."),
    csv: Path = typer.Option(None, help="Also write the table as CSV."),
) -> None:
    """Put several checkpoints side by side in one table and one plot."""
    import pushmodels
    from pushctl._checks import FIGURE_SUFFIXES, check_output_file

    if plot is not None:
        check_output_file(plot, FIGURE_SUFFIXES, "the comparison figure")
    if csv is not None:
        check_output_file(csv, (".csv",), "the comparison table")
    resolved = [pushmodels.resolve_checkpoint(c) for c in checkpoints]
    comparison = pushmodels.compare(resolved, dataset, plot_path=plot)
    print_table("comparison", _REPORT_COLUMNS, _report_rows(comparison.reports))
    if csv:
        comparison.table.to_csv(csv, index=False)
        typer.echo(f"wrote {csv}")
    if comparison.plot_path is not None:
        typer.echo(f"wrote {comparison.plot_path}")
