"""Gymnasium ids of the pushing environment, registered by ``import pushdata``.

Registration stores only the entry-point string ``"pushdata.sim.env:make_push_env"``: neither PyBullet nor
the environment module loads until ``gymnasium.make`` builds one. Without ``import pushdata``, Gymnasium's
``"module:id"`` form imports it first: ``gymnasium.make("pushdata:pushctl/Push-v0", shape="L")``.
"""

from __future__ import annotations

__all__ = ["ENV_ID", "register_envs"]

ENV_ID = "pushctl/Push-v0"
"""``gymnasium.make(ENV_ID, shape="L", task="forward")``: a :class:`~pushdata.sim.env.PushEnv` in a TimeLimit."""


def register_envs() -> None:
    """Register :data:`ENV_ID` with Gymnasium (idempotent)."""
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="pushdata.sim.env:make_push_env")
