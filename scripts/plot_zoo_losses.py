"""Draw the zoo's training and validation loss curves in one figure, like the paper's Figs. 1-6.

    python scripts/plot_zoo_losses.py --out results/zoo_loss_curves.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from pushmodels.pretrained import pretrained_path  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("results/zoo_loss_curves.png"))
    args = parser.parse_args()
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), sharey=True)
    for row, model in enumerate(("baseline", "deep")):
        for col, shape in enumerate(("U", "L", "M")):
            history = pd.read_csv(pretrained_path(f"{model}-{shape}") / "history.csv")
            ax = axes[row, col]
            ax.plot(history["epoch"], history["train_loss_m"] * 1e3, label="training")
            ax.plot(history["epoch"], history["val_loss_m"] * 1e3, label="validation")
            ax.set_yscale("log")
            ax.set_title(f"{model}-{shape}: best validation {history['val_loss_m'].min() * 1e3:.2f} mm")
            ax.grid(True, which="both", alpha=0.3)
            ax.set_xlabel("epoch")
            if col == 0:
                ax.set_ylabel("loss (mean point distance, mm)")
    axes[0, 0].legend()
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
