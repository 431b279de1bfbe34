"""The PyBullet Panda pushing simulator: executes ``u = [p, phi, l]`` on a shape.

Owns the simulator configuration (:mod:`pushdata.sim.config`, light to import), the geometry of a push
(:mod:`pushdata.sim.actions`), the object and table bodies and the friction model (:mod:`pushdata.sim.body`),
the Panda with its rod (:mod:`pushdata.sim.panda`), the :class:`Box` and :class:`Workspace` types
(:mod:`pushdata.sim.scene`), obstacle boxes in PyBullet (:mod:`pushdata.sim.obstacles`), :class:`PushSim`
itself (:mod:`pushdata.sim.simulator`) and :class:`PushEnv`, the Gymnasium environment on it
(:mod:`pushdata.sim.env`, registered as ``pushctl/Push-v0`` by :mod:`pushdata.sim.registration`).
Importing this package does not load PyBullet; the first use of :class:`PushSim` does.
"""

from typing import Any

from pushdata.sim.config import FRICTION_MODELS, ActionBounds, SimConfig
from pushdata.sim.scene import Box, Workspace

_SIMULATOR_NAMES = ("FAILURE_REASONS", "REACH_M", "PushResult", "PushSim", "SimStats")


def __getattr__(name: str) -> Any:
    """Lazy exports of :mod:`pushdata.sim.simulator` (it pulls in PyBullet)."""
    if name in _SIMULATOR_NAMES:
        from pushdata.sim import simulator

        return getattr(simulator, name)
    if name == "PushEnv":
        from pushdata.sim import env

        return env.PushEnv
    raise AttributeError(f"module 'pushdata.sim' has no attribute {name!r}")


__all__ = ["FRICTION_MODELS", "ActionBounds", "Box", "PushEnv", "SimConfig", "Workspace", *_SIMULATOR_NAMES]
