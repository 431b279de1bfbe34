"""Minari export: a real small dataset round-trips through ``minari.load_dataset`` episode by episode."""

from __future__ import annotations

import builtins
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from pushdata.errors import DatasetError, MissingDependencyError
from pushdata.format.reader import Dataset
from pushdata.planar import mean_point_distance

minari = pytest.importorskip("minari", reason="minari is not installed (pip install 'pushctl[minari]')")

from pushdata.format.minari_export import export_minari, minari_dataset_root  # noqa: E402

DATASET_ID = "pushctl/U-v0"


@pytest.fixture()
def minari_root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    root = tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    return root


def test_round_trip_gives_every_trajectory_as_an_episode(small_dataset_path: Path, minari_root: Path) -> None:
    ds = Dataset(small_dataset_path)
    written = export_minari(small_dataset_path, DATASET_ID)
    assert written == minari_root / DATASET_ID and minari_dataset_root() == minari_root
    exported = minari.load_dataset(DATASET_ID)
    kept = [k for k in range(ds.n_trajectories) if len(ds.trajectory(k)[1]) > 0]
    assert exported.total_episodes == len(kept)
    assert exported.total_steps == sum(len(ds.trajectory(k)[1]) for k in kept)
    assert exported.spec.env_spec is not None and exported.spec.env_spec.id == "pushctl/Push-v0"
    assert exported.spec.env_spec.kwargs == {"shape": "U"}
    seeds = [m["seed"] for m in exported.storage.get_episode_metadata(range(len(kept)))]
    assert seeds == [int(ds.trajectory_seed[k]) for k in kept]
    for episode, k in zip(exported.iterate_episodes(), kept, strict=True):
        states, actions = ds.trajectory(k)
        assert exported.observation_space.contains(episode.observations[0])
        np.testing.assert_array_equal(episode.observations[:, :3], states)
        np.testing.assert_array_equal(episode.observations[:, 3:], np.broadcast_to(states[-1], states.shape))
        np.testing.assert_array_equal(episode.actions["p"], actions[:, 0].astype(np.int64))
        np.testing.assert_array_equal(episode.actions["push"], actions[:, 1:])
        np.testing.assert_allclose(episode.rewards, -mean_point_distance(ds.shape.cloud_body, states[1:],
                                                                          states[-1]))
        assert episode.rewards[-1] == pytest.approx(0.0, abs=1e-12)
        assert episode.terminations.tolist() == [False] * (len(actions) - 1) + [True]
        assert not episode.truncations.any()


def test_recovered_environment_accepts_the_exported_actions(small_dataset_path: Path, minari_root: Path) -> None:
    export_minari(small_dataset_path, DATASET_ID)
    exported = minari.load_dataset(DATASET_ID)
    env = exported.recover_environment()
    try:
        episode = next(exported.iterate_episodes())
        action = {"p": int(episode.actions["p"][0]), "push": episode.actions["push"][0]}
        assert env.action_space.contains(action) and env.observation_space == exported.observation_space
    finally:
        env.close()


def test_existing_id_is_refused_unless_overwrite(small_dataset_path: Path, minari_root: Path) -> None:
    export_minari(small_dataset_path, DATASET_ID)
    with pytest.raises(DatasetError, match="already exists.*--overwrite"):
        export_minari(small_dataset_path, DATASET_ID)
    export_minari(small_dataset_path, DATASET_ID, overwrite=True)
    assert minari.load_dataset(DATASET_ID).total_episodes > 0


def test_bad_id_names_the_form(small_dataset_path: Path, minari_root: Path) -> None:
    with pytest.raises(DatasetError, match="name-v<N>"):
        export_minari(small_dataset_path, "pushctl/U")
    assert not (minari_root / "pushctl" / "U").exists()


def test_custom_shape_gets_spaces_but_no_env_spec(small_dataset_path: Path, minari_root: Path) -> None:
    ds = Dataset(small_dataset_path)  # the same data, as if pushed on a shape that is not built in
    ds.shape = _renamed(ds.shape, "my_part")
    ds.shapes = [ds.shape]
    export_minari(ds, "pushctl/part-v0")
    exported = minari.load_dataset("pushctl/part-v0")
    assert exported.spec.env_spec is None and exported.total_episodes > 0
    assert exported.action_space["p"].n == len(ds.shape.perimeter_points_body)


def test_missing_minari_names_the_install_command(small_dataset_path: Path, minari_root: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__

    def no_minari(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "minari" or name.startswith("minari."):
            raise ImportError("No module named 'minari'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_minari)
    monkeypatch.delitem(sys.modules, "minari")
    with pytest.raises(MissingDependencyError, match=r"pip install 'pushctl\[minari\]'"):
        export_minari(small_dataset_path, DATASET_ID)


def _renamed(shape: Any, name: str) -> Any:
    from pushdata.shapes.shape import Shape

    data = shape.to_dict()
    data["name"] = name
    return Shape.from_dict(data)
