"""Write the Markdown dataset card of a dataset file (what datasets/*.md are).

    python scripts/dataset_card.py datasets/U.h5        # -> datasets/U.md

The card starts with YAML front matter in the Hugging Face style (license, tags, task_categories,
size_categories, and under ``pushctl`` the file's SHA-256, build command, schema version and size), so the
file and its card can be published as a Hub dataset as they are.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from pushdata import load
from pushmodels.cards import LICENSE, front_matter

TAGS = ("robotics", "pushing", "planar-pushing", "pybullet", "franka-panda", "simulation", "hdf5")


def _size_category(n: int) -> str:
    """The Hugging Face ``size_categories`` bucket of ``n`` rows (transitions)."""
    for limit, label in ((1_000, "n<1K"), (10_000, "1K<n<10K"), (100_000, "10K<n<100K"),
                         (1_000_000, "100K<n<1M"), (10_000_000, "1M<n<10M")):
        if n < limit:
            return label
    return "n>10M"


def metadata(path: Path) -> dict:
    """The card's front matter (a dict) for the dataset at ``path``."""
    ds = load(path)
    summary = ds.summary()
    return {
        "license": LICENSE,
        "pretty_name": f"pushctl {ds.shape.name} pushes",
        "tags": [*TAGS, f"shape-{ds.shape.name}"],
        "task_categories": ["robotics"],
        "size_categories": [_size_category(ds.n_transitions)],
        "pushctl": {
            "file": path.name,
            "sha256": ds.sha256,
            "build_command": ds.command.replace("--overwrite", "").strip() if ds.command else None,
            "schema_version": ds.schema_version,
            "shape": ds.shape.name,
            "trajectories": ds.n_trajectories,
            "transitions": ds.n_transitions,
            "seed": ds.seed,
            "file_size_bytes": summary["file_size_bytes"],
        },
    }


def card(path: Path) -> str:
    """The card's Markdown text for the dataset at ``path``."""
    ds = load(path)
    summary, sim = ds.summary(), ds.sim_config
    bounds, shape = sim["bounds"], ds.shape
    name = path.stem
    return front_matter(metadata(path)) + f"""
# Dataset card: `{path.name}`

Random pushes of the **{shape.name}** shape ({shape.extent[0]:.3f} x {shape.extent[1]:.3f} m, {shape.mass} kg,
{shape.n_perimeter} perimeter points of which {int(shape.reachable.sum())} reachable) by a simulated Franka Panda
with a {2 * shape.pusher_radius * 1000:.0f} mm rod pusher in PyBullet.

| | |
|---|---|
| built with | `{ds.command}` |
| schema | {ds.schema_version} (see `docs/FORMAT.md`) |
| created | {ds.created} with pushctl {ds.package_version} |
| seed | {ds.seed}: trajectory *i* draws its start pose from `SeedSequence([{ds.seed}, i])` and its actions from `SeedSequence([{ds.seed}, i, 1])`; any `--workers` gives the same data |
| trajectories | {ds.n_trajectories} x up to {ds.collect_config.get('steps', '?')} pushes |
| transitions | {ds.n_transitions} |
| ended early | {ds.n_failed} ({summary['failed_trajectories'] or 'none'}); the failed push is not stored |
| mean displacement / rotation per push | {summary['mean_displacement_m'] * 1000:.1f} mm / {math.degrees(summary['mean_rotation_rad']):.1f} deg |
| actions | p uniform over reachable points, phi uniform in +-{bounds['max_phi']:.3f} rad, l uniform in [{bounds['min_push_length']}, {bounds['max_push_length']}] m; geometrically infeasible draws are redrawn (`pushdata/collect.py`) |
| start poses | uniform in x {sim['start_low'][0]}..{sim['start_high'][0]} m, y {sim['start_low'][1]}..{sim['start_high'][1]} m, any heading |
| physics | time step {sim['time_step']:.5f} s, push speed {sim['push_speed']} m/s, friction model `{sim.get('friction_model')}`, table friction {sim['table_friction']}, pusher friction {sim['pusher_friction']} |
| size | {summary['file_size_bytes'] / 1e6:.2f} MB |
| SHA-256 | `{ds.sha256}` |

Rebuild and check it:
```
{ds.command.replace('--overwrite', '').strip()} --out /tmp/{name}.h5
pushctl dataset validate {path}
```
The full simulator configuration is stored in the file (`pushctl dataset info {path} --json`).
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("paths", nargs="+", type=Path)
    for path in parser.parse_args().paths:
        path.with_suffix(".md").write_text(card(path))
        print(f"wrote {path.with_suffix('.md')}")


if __name__ == "__main__":
    main()
