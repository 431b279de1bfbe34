"""Write the model card README.md of checkpoint folders from their config.json (what pushmodels/zoo/*/README.md are).

    python scripts/model_cards.py                       # every zoo checkpoint
    python scripts/model_cards.py checkpoints/deep-U    # any checkpoint folder

Only README.md is written: the weights, config.json, history.csv and loss.png stay as they are. Shape-general
checkpoints (pointnet-any) get their own card (:mod:`pushmodels.cards_general`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pushmodels.checkpoint import write_model_card
from pushmodels.pretrained import ZOO_DIR, list_pretrained


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="*", type=Path, help="checkpoint folders (default: the zoo's)")
    given = parser.parse_args().folders
    folders = given or [Path(r["path"]) for r in list_pretrained(root=ZOO_DIR)]
    for folder in folders:
        print(f"wrote {write_model_card(folder)}")


if __name__ == "__main__":
    main()
