"""Compare the friction models: does the same body-frame push turn the object the same at every heading?

Pushes the U at its bottom-edge point nearest the middle (p = 34 of 48, 1.9 mm off centre), phi = 0,
l = 0.05 m, from seven headings, with PyBullet's friction and with pushctl's uniform-pressure model, and
prints the turn (degrees) of each push. Physics says the turn must not depend on the heading.

    python scripts/bench_friction.py
"""

from __future__ import annotations

import math

import numpy as np

from pushdata import get_shape
from pushdata.planar import wrap_angle
from pushdata.sim import PushSim
from pushdata.sim.config import FRICTION_MODELS, SimConfig


def main() -> None:
    shape = get_shape("U")
    points = shape.perimeter_points_body
    bottom = np.flatnonzero(np.isclose(points[:, 1], shape.polygon_body[:, 1].min()))
    p = int(bottom[np.argmin(np.abs(points[bottom, 0]))])
    headings = np.linspace(-3.0, 3.0, 7)
    for model in FRICTION_MODELS:
        with PushSim(shape, SimConfig(friction_model=model)) as sim:
            turns = []
            for theta in headings:
                sim.set_state([0.55, 0.0, theta])
                after = sim.push([p, 0.0, 0.05]).state_after
                turns.append(math.degrees(wrap_angle(after[2] - theta)))
        print(f"{model:>17}: turn {np.round(turns, 2).tolist()} deg, spread {np.ptp(turns):.2f} deg")


if __name__ == "__main__":
    main()
