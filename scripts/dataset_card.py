"""Write the Markdown dataset card of a dataset file (what datasets/*.md are).

    python scripts/dataset_card.py datasets/U.h5        # -> datasets/U.md
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from pushdata import load


def card(path: Path) -> str:
    """The card's Markdown text for the dataset at ``path``."""
    ds = load(path)
    summary, sim = ds.summary(), ds.sim_config
    bounds, shape = sim["bounds"], ds.shape
    name = path.stem
    return f"""# Dataset card: `{path.name}`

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
