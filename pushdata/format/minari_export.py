"""Export a pushdata dataset as a `Minari <https://minari.farama.org>`_ dataset, with Minari's own API.

``pushctl dataset export datasets/U.h5 --to minari --id pushctl/U-v0`` (or :func:`export_minari`) writes
every trajectory as one Minari episode into Minari's dataset root (``~/.minari/datasets``, or
``$MINARI_DATASETS_PATH``), so that ``minari.load_dataset("pushctl/U-v0")`` reads it. Minari is optional:
``pip install 'pushctl[minari]'``.

An episode is what :class:`~pushdata.sim.env.PushEnv` (``pushctl/Push-v0``) would have given for that
trajectory, with the trajectory's last state as the goal (a hindsight goal: the random pushes had none):

- ``observations`` ``(T+1, 6)`` float64: ``[x, y, theta, x_g, y_g, theta_g]`` (world frame; m, m, rad),
  clipped to the observation space (the table), as the environment does;
- ``actions``: the environment's ``Dict`` action space, ``{"p": (T,) int64, "push": (T, 2) float64 [phi, l]}``;
- ``rewards`` ``(T,)``: ``-d``, the mean distance (m) between the shape's cloud at the pose after the push and at
  the goal (the environment's reward; the dataset holds no refused push, so no penalty applies);
- ``terminations``: only the last step (the goal is reached there, ``d = 0``); ``truncations``: none;
- ``seed``: the trajectory's seed (``/trajectories/seed``).

The env spec stored with the dataset is that of ``pushctl/Push-v0`` with ``shape=<the dataset's shape name>``,
when the shape is a built-in one (same geometry) and the dataset was made with the default
:class:`~pushdata.sim.SimConfig`; otherwise no env spec is stored, only the observation and action spaces of a
``PushEnv`` of that shape and simulator settings (``recover_environment`` then has nothing to build). A
trajectory without pushes (its first push failed) has nothing to learn from and is left out. Multi-shape files
are refused (a Minari dataset has one observation space, and the spec names one shape).
"""

from __future__ import annotations

import os
import shutil
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from pushdata.errors import DatasetError, MissingDependencyError, ShapeError
from pushdata.format.loader import load
from pushdata.format.protocol import DatasetLike
from pushdata.planar import mean_point_distance
from pushdata.shapes.shape import Shape, get_shape

__all__ = ["export_minari", "minari_dataset_root"]

_INSTALL = "pip install 'pushctl[minari]'"


def _import_minari() -> Any:
    try:
        import minari
    except ImportError as exc:
        raise MissingDependencyError(f"exporting to Minari needs the minari package: {_INSTALL}") from exc
    return minari


def minari_dataset_root() -> Path:
    """Minari's local dataset root: ``$MINARI_DATASETS_PATH``, or ``~/.minari/datasets``."""
    _import_minari()
    from minari.storage.datasets_root_dir import get_dataset_path

    return Path(get_dataset_path())


def export_minari(dataset: DatasetLike | str | Path, dataset_id: str, *, overwrite: bool = False,
                  author: str | None = None, description: str | None = None) -> Path:
    """Write ``dataset`` as the Minari dataset ``dataset_id`` (one episode per trajectory; see the module doc).

    Args:
        dataset: an opened dataset, or the path of a file or shard folder.
        dataset_id: Minari's ``(namespace/)name-v<version>``, e.g. ``"pushctl/U-v0"``.
        overwrite: replace a local Minari dataset of that id (otherwise it is refused).
        author: stored in Minari's metadata.
        description: stored in Minari's metadata (default: what the export holds and the build command).

    Returns:
        The Minari dataset's folder (inside :func:`minari_dataset_root`).

    Raises:
        MissingDependencyError: minari is not installed.
        DatasetError: a multi-shape file, an id that exists (without ``overwrite``) or that Minari refuses, or
            actions outside the environment's action space.
    """
    minari = _import_minari()
    from minari.data_collector import EpisodeBuffer
    from minari.dataset.minari_dataset import parse_dataset_id
    from minari.storage.datasets_root_dir import get_dataset_path

    from pushdata.sim.config import SimConfig
    from pushdata.sim.env import PushEnv

    ds = load(dataset) if isinstance(dataset, (str, Path)) else dataset
    if any(len(part.shapes) > 1 for part in ds.shards):
        raise DatasetError("a multi-shape dataset cannot be exported to Minari (one observation space and one "
                           "env spec per Minari dataset); export each shape's dataset on its own.")
    try:
        parse_dataset_id(dataset_id)
    except (ValueError, TypeError) as exc:  # minari 0.5.4 raises TypeError on a missing -v<N>
        raise DatasetError(f"Minari refuses the id {dataset_id!r} ({type(exc).__name__}: {exc}); use "
                           "'(namespace/)name-v<N>', e.g. 'pushctl/U-v0'.") from exc
    target = Path(get_dataset_path(dataset_id))
    if target.exists():
        if not overwrite:
            raise DatasetError(f"the Minari dataset {dataset_id!r} already exists ({str(target)!r}); choose "
                               "another id (or version) or pass --overwrite.")
        minari.delete_dataset(dataset_id)

    first = ds.shards[0]
    shape, sim_config = first.shape, SimConfig.from_dict(first.sim_config)
    registered = _registered_name(shape) if sim_config.to_dict() == SimConfig().to_dict() else None
    env: Any
    if registered is not None:
        import gymnasium

        from pushdata.sim.registration import ENV_ID, register_envs

        register_envs()
        env = gymnasium.make(ENV_ID, shape=registered)
    else:
        env = PushEnv(shape=shape, sim_config=sim_config)
    try:
        observation_space, action_space = env.observation_space, env.action_space
        low, high = observation_space.low, observation_space.high
        episodes = [
            episode for part in ds.shards
            for episode in _episodes(part, low, high, action_space, EpisodeBuffer)
        ]
        if not episodes:
            raise DatasetError("the dataset has no trajectory with a push; nothing to export to Minari.")
        try:
            with warnings.catch_warnings():  # Minari's reminders of metadata it treats as optional
                warnings.filterwarnings("ignore", message=".* is set to None", category=UserWarning)
                warnings.filterwarnings("ignore", message="env_spec is None", category=UserWarning)
                minari.create_dataset_from_buffers(
                    dataset_id, episodes, env=env if registered is not None else None,
                    observation_space=observation_space, action_space=action_space,
                    algorithm_name="pushctl random pushes", author=author,
                    description=description or _description(ds, registered), data_format="hdf5",
                )
        except BaseException as exc:
            shutil.rmtree(target, ignore_errors=True)  # no half-written dataset under the id
            if isinstance(exc, ValueError):
                raise DatasetError(f"Minari could not write {dataset_id!r}: {exc}") from exc
            raise
    finally:
        env.close()
    return target


def _registered_name(shape: Shape) -> str | None:
    """The built-in shape name of ``shape`` if it is one (same geometry), else None."""
    try:
        builtin = get_shape(shape.name)
    except (ShapeError, OSError):
        return None
    return shape.name if builtin.same_geometry(shape) and not os.path.exists(shape.name) else None


def _episodes(part: Any, low: np.ndarray, high: np.ndarray, action_space: Any, buffer: Any) -> list[Any]:
    """One EpisodeBuffer per trajectory of one file that has at least one push."""
    offsets, states, actions = part.state_offsets, np.asarray(part.states), np.asarray(part.actions)
    n_p = action_space["p"].n
    push_low, push_high = action_space["push"].low, action_space["push"].high
    out = []
    for k in range(len(offsets) - 1):
        lo, hi = int(offsets[k]), int(offsets[k + 1])
        if hi - lo < 2:
            continue
        s, a = states[lo:hi], actions[lo - k: hi - k - 1]
        p = a[:, 0].astype(np.int64)
        if (p < 0).any() or (p >= n_p).any() or (a[:, 1:] < push_low).any() or (a[:, 1:] > push_high).any():
            raise DatasetError(f"{str(part.path)!r}: trajectory {k} has actions outside the environment's action "
                               f"space (p in 0..{n_p - 1}, [phi, l] in {list(push_low)}..{list(push_high)}).")
        goal = s[-1]
        observations = np.clip(np.concatenate([s, np.broadcast_to(goal, s.shape)], axis=1), low, high)
        rewards = -np.asarray(mean_point_distance(part.shape.cloud_body, s[1:], goal), dtype=np.float64)
        terminations = np.zeros(len(a), dtype=bool)
        terminations[-1] = True
        out.append(buffer(
            seed=int(part.trajectory_seed[k]), observations=observations,
            actions={"p": p, "push": np.ascontiguousarray(a[:, 1:], dtype=np.float64)},
            rewards=rewards, terminations=terminations, truncations=np.zeros(len(a), dtype=bool),
        ))
    return out


def _description(ds: DatasetLike, registered: str | None) -> str:
    first = ds.shards[0]
    spec = (f"env pushctl/Push-v0 with shape={registered!r}" if registered is not None
            else "no env spec (a custom shape or simulator settings)")
    command = getattr(first, "command", "") or "-"
    return (f"pushctl random pushes of shape {first.shape.name!r}: {ds.n_trajectories} trajectories, "
            f"{ds.n_transitions} pushes; {spec}. Observations [x, y, theta, goal x, y, theta] (m, rad), the goal "
            f"being each trajectory's last state; actions {{p, push: [phi, l]}}; rewards minus the goal distance "
            f"(m). Built with: {command}")
