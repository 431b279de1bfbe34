"""``pushctl zoo train --model pointnet`` and ``pushctl zoo finetune``: the shape-general model.

Examples::

    pushctl shape random --count 300 --seed 5 --out shapes/mine      # or shapes/family, the zoo's 400 (in git)
    pushctl dataset build --shape shapes/mine --trajectories 20 --seed 0 --out data/mine
    pushctl zoo train --model pointnet --dataset data/mine --out checkpoints/pointnet-mine
    pushctl zoo eval pointnet-any --dataset my_part.h5                       # zero-shot on a new shape
    pushctl zoo finetune pointnet-any --dataset my_part.h5 --out checkpoints/pointnet-my_part
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from pushctl._progress import progress_bar

if TYPE_CHECKING:
    from pushmodels.shape_general import ShapeGeneralConfig


def _command() -> str:
    return "pushctl " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else ""


def _config(epochs: int | None, lr: float | None, seed: int, threads: int | None, *,
            finetuning: bool, holdout: float | None = None, views: int | None = None) -> ShapeGeneralConfig:
    from pushmodels.shape_general import ShapeGeneralConfig

    options: dict[str, Any] = {"seed": seed}
    if threads is not None:  # else the config's default, one thread
        options["threads"] = threads
    if epochs is not None:
        options["epochs"] = epochs
    if lr is not None:
        options["learning_rate"] = lr
    if holdout is not None:
        options["holdout_trajectories"] = holdout
    if views is not None:
        options["views"] = views
    if finetuning:  # one shape: the library's fine-tuning defaults
        return ShapeGeneralConfig.for_finetuning(**options)
    return ShapeGeneralConfig(**options)


def train_shape_general(dataset: Path, out: Path | None, epochs: int | None, lr: float | None, seed: int,
                        threads: int | None, overwrite: bool) -> None:
    """The ``zoo train`` path of a shape-general model: many shapes in, one checkpoint out."""
    from pushmodels.shape_general import train_pointnet

    config = _config(epochs, lr, seed, threads, finetuning=False)
    target = out or Path("checkpoints") / "pointnet-any"
    with progress_bar("pointnet (all shapes)", total=config.epochs) as bar:
        result = train_pointnet([dataset], target, config, command=_command(), overwrite=overwrite,
                                callback=lambda r: bar.advance(info=f"train {r.train_loss * 1e3:.2f} mm  "
                                                                    f"unseen shapes {r.val_loss * 1e3:.2f} mm"))
    best = min(r.val_loss for r in result.history)
    typer.echo(f"wrote {result.out_dir}: {result.n_shapes} shapes, {result.n_transitions} transitions; best error "
               f"on the held-out shapes {best * 1e3:.2f} mm per point after {len(result.history)} epochs")


def finetune_command(
    checkpoint: str = typer.Argument(..., help="A shape-general checkpoint: pointnet-any or a folder."),
    dataset: Path = typer.Option(..., help="Pushes of the new shape (a few hundred are enough)."),
    out: Path = typer.Option(..., "--out", "-o", help="Folder of the fine-tuned checkpoint."),
    epochs: int = typer.Option(None, help="Epochs (default 800: about 30 s for 200 pushes)."),
    lr: float = typer.Option(None, help="Peak learning rate (default 5e-4)."),
    holdout: float = typer.Option(None, help="Fraction of the trajectories held out to report a validation error "
                                             "and keep the best epoch (default 0: train on all, keep the last)."),
    seed: int = typer.Option(0, help="Seed of the split, the batches and the augmentations."),
    threads: int = typer.Option(None, help="torch CPU threads (default 1)."),
    views: int = typer.Option(None, help="Body frames the fine-tuned model averages its prediction over (default "
                                         "4: two turns, each also mirrored; 1: a single pass, 4x faster "
                                         "planning)."),
    overwrite: bool = typer.Option(False, help="Replace an existing checkpoint folder."),
) -> None:
    """Adapt a shape-general model to one shape with a few hundred of its pushes."""
    import pushmodels
    from pushmodels.checkpoint import check_out_dir
    from pushmodels.shape_general import finetune_checkpoint

    check_out_dir(out, overwrite=overwrite)
    config = _config(epochs, lr, seed, threads, finetuning=True, holdout=holdout, views=views)
    loaded = pushmodels.resolve_checkpoint(checkpoint)
    if not getattr(loaded.model, "shape_general", False):  # before the progress bar
        from pushmodels.errors import CheckpointError

        raise CheckpointError(f"{loaded.name!r} is a per-shape {loaded.model.model_name!r} model; only "
                              "shape-general models (pointnet) are fine-tuned. Train a per-shape model with "
                              "`pushctl zoo train` instead.")
    label = "held-out" if config.holdout_trajectories > 0 else "training"
    with progress_bar(f"fine-tuning {loaded.name}", total=config.epochs) as bar:
        result = finetune_checkpoint(loaded, dataset, out, config, command=_command(),
                                     overwrite=overwrite,
                                     callback=lambda r: bar.advance(info=f"{label} {r.val_loss * 1e3:.2f} mm"))
    if result.split["validation_trajectories"]:
        best = min(r.val_loss for r in result.history)
        summary = f"best held-out error {best * 1e3:.2f} mm per point"
    else:
        summary = f"final training error {result.history[-1].train_loss * 1e3:.2f} mm per point (nothing held out)"
    typer.echo(f"wrote {result.out_dir}: {result.n_transitions} transitions; {summary}")
