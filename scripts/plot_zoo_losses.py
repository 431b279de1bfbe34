"""Draw the zoo's training and validation loss curves in one figure, like the paper's Figs. 1-6.

    python scripts/plot_zoo_losses.py --out results/zoo_loss_curves.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from pushdata.figures import save_figure
from pushmodels.plots import plot_loss_curve
from pushmodels.pretrained import pretrained_path


def plot_zoo_losses(fig: Figure | None = None) -> Figure:
    """One panel per zoo checkpoint (rows: baseline, deep; columns: U, L, M), losses in mm per point."""
    fig = fig or Figure(figsize=(13, 7), layout="tight")
    axes = fig.subplots(2, 3, sharey=True)
    for row, model in enumerate(("baseline", "deep")):
        for col, shape in enumerate(("U", "L", "M")):
            history = pd.read_csv(pretrained_path(f"{model}-{shape}") / "history.csv")
            ax = axes[row, col]
            plot_loss_curve(history["train_loss_m"].tolist(), history["val_loss_m"].tolist(), mm=True, ax=ax,
                            title=f"{model}-{shape}: best validation {history['val_loss_m'].min() * 1e3:.2f} mm")
            if col != 0:
                ax.set_ylabel("")
            if (row, col) != (0, 0):
                ax.get_legend().remove()
    return fig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("results/zoo_loss_curves.png"))
    args = parser.parse_args()
    print(f"wrote {save_figure(plot_zoo_losses(), args.out, dpi=120)}")


if __name__ == "__main__":
    main()
