"""Hostile and careless inputs to pushdata (issue 9): names, sizes, types, shard folders, merges, upgrades.

Real HDF5 files in the test's temp dir; nothing here runs the simulator.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

from pushdata import DatasetError, ShapeError, get_shape
from pushdata.collect.trajectory import CollectConfig
from pushdata.format.loader import load, validate_file
from pushdata.format.manifest import MANIFEST_NAME, write_manifest
from pushdata.format.merge import merge_datasets
from pushdata.format.migrate import upgrade_file
from pushdata.format.records import TrajectoryRecord
from pushdata.format.sharded import ShardedDataset, shard_name
from pushdata.format.writer import write_dataset
from pushdata.shapes.shape import MAX_PERIMETER_POINTS, MAX_VERTICES, Shape
from pushdata.sim.config import SimConfig

SHAPE = get_shape("U")
SQUARE = [[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]]


def _records(indices: range, seed: int = 0) -> list[TrajectoryRecord]:
    rng = np.random.default_rng([seed, indices.start])
    records = []
    for index in indices:
        states = np.c_[rng.uniform(0.4, 0.6, (4, 2)), rng.uniform(-3, 3, 4)]
        actions = np.c_[rng.choice(SHAPE.reachable_indices, 3), rng.uniform(-1, 1, 3), rng.uniform(0, 0.1, 3)]
        records.append(TrajectoryRecord(states, actions, "ok", 1000 * seed + index, index))
    return records


def _shard_folder(folder: Path, n_shards: int = 3, size: int = 2, manifest: bool = True) -> list[Path]:
    config, sim = CollectConfig(trajectories=n_shards * size, seed=4), SimConfig()
    folder.mkdir()
    paths = [write_dataset(folder / shard_name("U", 4, k), SHAPE, _records(range(k * size, (k + 1) * size)),
                           seed=4, sim_config=sim.to_dict(), collect_config=config.to_dict(),
                           command=f"pushctl dataset build --shape U --out {folder}")
             for k in range(n_shards)]
    if manifest:
        write_manifest(folder, SHAPE, config, sim, paths)
    return paths


def _shape_file(path: Path, **fields: Any) -> Path:
    path.write_text(json.dumps({"vertices": SQUARE, **fields}))
    return path


# ---------------------------------------------------------------------- 1: names never become paths
@pytest.mark.parametrize("name", ["../../victim/x", "/tmp/abs", "a/b", "..", ".hidden", "x" * 65, "a b", "", 7])
def test_unsafe_shape_names_are_refused(tmp_path: Path, name: Any) -> None:
    with pytest.raises(ShapeError, match="not allowed"):
        get_shape(_shape_file(tmp_path / "s.json", name=name))


def test_a_file_stem_becomes_a_safe_name(tmp_path: Path) -> None:
    assert get_shape(_shape_file(tmp_path / "my part (v2).json")).name == "my_part__v2_"


# ---------------------------------------------------------------------- 4, 10, 11: types and sizes
@pytest.mark.parametrize(("fields", "message"), [
    ({"mass": "heavy"}, "mass must be a number"),
    ({"mass": True}, "mass must be a number"),
    ({"friction": [1]}, "friction must be a number"),
    ({"n_perimeter": "many"}, "n_perimeter must be an integer"),
    ({"n_perimeter": 4.7}, "n_perimeter must be an integer"),
    ({"n_perimeter": 10**9}, f"outside \\[4, {MAX_PERIMETER_POINTS}\\]"),
    ({"n_cloud": 10**8}, "n_cloud"),
    ({"units": ["m"]}, "units"),
    ({"thickness": "thin"}, "thickness must be a number"),
    ({"vertices": [[0, 0], [0.1, "x"], [0.1, 0.1]]}, "number pairs"),
    ({"vertices": [[0, 0], [0.05, 0], [0.1, 0]]}, "one straight line"),
    ({"name": "L"}, "like the built-in shape"),
])
def test_bad_shape_fields_are_one_clear_error(tmp_path: Path, fields: dict[str, Any], message: str) -> None:
    with pytest.raises(ShapeError, match=message):
        get_shape(_shape_file(tmp_path / "s.json", **fields))


def test_deep_json_and_many_vertices_are_refused(tmp_path: Path) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ShapeError, match="nested too deeply"):
        get_shape(deep)
    t = np.linspace(0, 2 * np.pi, 5000, endpoint=False)
    with pytest.raises(ShapeError, match=f"limit of {MAX_VERTICES}"):
        Shape("circle", np.c_[0.1 * np.cos(t), 0.1 * np.sin(t)])


def test_sim_config_that_is_not_an_object_is_refused(tmp_path: Path) -> None:
    path = write_dataset(tmp_path / "d.h5", SHAPE, _records(range(2)), seed=0, sim_config={}, collect_config={})
    with h5py.File(path, "a") as f:
        f.attrs["sim_config"] = "[]"
    with pytest.raises(DatasetError, match="'sim_config' attribute must be a JSON object"):
        load(path)


def test_a_huge_declared_array_in_a_tiny_file_is_refused_before_reading(tmp_path: Path) -> None:
    path = write_dataset(tmp_path / "d.h5", SHAPE, _records(range(2)), seed=0, sim_config={}, collect_config={})
    with h5py.File(path, "a") as f:
        del f["clouds"]
        f.create_dataset("clouds", shape=(10**8, 64, 2), dtype=np.float32, chunks=(1024, 64, 2))  # never written
    assert path.stat().st_size < 100_000
    with pytest.raises(DatasetError, match="declares shape .* stores only"):
        validate_file(path)


def test_a_builtin_name_on_another_geometry_fails_validation(tmp_path: Path) -> None:
    path = write_dataset(tmp_path / "d.h5", SHAPE, _records(range(2)), seed=0, sim_config={}, collect_config={})
    with h5py.File(path, "a") as f:
        described = json.loads(f.attrs["shape"])
        f.attrs["shape"] = json.dumps(dict(described, name="L"))
        f.attrs["shape_name"] = "L"
    assert any("like the built-in shape" in p for p in validate_file(path))


# ---------------------------------------------------------------------- 2, 3: shard folders
def test_a_complete_folder_loads_and_validates(tmp_path: Path) -> None:
    _shard_folder(tmp_path / "f")
    ds = load(tmp_path / "f")
    assert ds.n_trajectories == 6 and validate_file(tmp_path / "f") == []
    manifest = json.loads((tmp_path / "f" / MANIFEST_NAME).read_text())
    assert all(entry["bytes"] > 0 for entry in manifest["shards"])


def test_an_edited_shard_fails_validate_and_merge(tmp_path: Path) -> None:
    paths = _shard_folder(tmp_path / "f")
    with h5py.File(paths[1], "r") as f:  # a byte inside the stored cloud data, not the file's own structures
        chunk = f["clouds"].id.get_chunk_info(0)
    data = bytearray(paths[1].read_bytes())
    data[chunk.byte_offset + chunk.size // 2] ^= 0xFF  # same size: only the SHA-256 tells
    paths[1].write_bytes(bytes(data))
    assert any("SHA-256" in p for p in validate_file(tmp_path / "f"))
    with pytest.raises(DatasetError, match="SHA-256"):
        merge_datasets([tmp_path / "f"], tmp_path / "m.h5")
    assert not (tmp_path / "m.h5").exists()


def test_a_shard_replaced_by_a_copy_of_another_is_refused_on_load(tmp_path: Path) -> None:
    paths = _shard_folder(tmp_path / "f")
    shutil.copyfile(paths[0], paths[2])
    with pytest.raises(DatasetError, match="does not match its manifest"):
        load(tmp_path / "f")


@pytest.mark.parametrize("entry", ["../outside.h5", "/etc/passwd", "sub/x.h5"])
def test_manifest_entries_outside_the_folder_are_refused(tmp_path: Path, entry: str) -> None:
    _shard_folder(tmp_path / "f")
    (tmp_path / "outside.h5").write_bytes(b"")
    manifest_path = tmp_path / "f" / MANIFEST_NAME
    manifest = json.loads(manifest_path.read_text())
    manifest["shards"][0]["file"] = entry
    manifest_path.write_text(json.dumps(manifest))
    with pytest.raises(DatasetError, match="not a shard file name inside the folder"):
        ShardedDataset(tmp_path / "f")


def test_an_unlisted_or_resized_shard_is_refused(tmp_path: Path) -> None:
    paths = _shard_folder(tmp_path / "f")
    shutil.copyfile(paths[0], tmp_path / "f" / "U-seed4-shard00009.h5")
    with pytest.raises(DatasetError, match="not in the manifest"):
        load(tmp_path / "f")
    (tmp_path / "f" / "U-seed4-shard00009.h5").unlink()
    with open(paths[0], "ab") as handle:
        handle.write(b"\0")
    with pytest.raises(DatasetError, match="bytes, the manifest records"):
        load(tmp_path / "f")


def test_an_incomplete_folder_names_the_command_and_needs_a_flag(tmp_path: Path) -> None:
    paths = _shard_folder(tmp_path / "f", manifest=False)
    paths[1].unlink()
    with pytest.raises(DatasetError, match=r"incomplete build \(2 shards, 4 of 6 trajectories.*"
                                           r"pushctl dataset build --shape U --out .*--allow-incomplete"):
        load(tmp_path / "f")
    assert load(tmp_path / "f", allow_incomplete=True).n_trajectories == 4
    assert any("incomplete build" in p for p in validate_file(tmp_path / "f", allow_incomplete=True))


# ---------------------------------------------------------------------- 7: duplicates
def test_merge_refuses_the_same_trajectories_twice(tmp_path: Path) -> None:
    _shard_folder(tmp_path / "f")
    one = merge_datasets([tmp_path / "f"], tmp_path / "one.h5")
    for inputs in ([one, one], [one, tmp_path / "f"]):
        with pytest.raises(DatasetError, match="again \\(same seed and start\\)"):
            merge_datasets(inputs, tmp_path / "two.h5")
    assert not (tmp_path / "two.h5").exists()


# ---------------------------------------------------------------------- 6: upgrade validates what it writes
def _v0(path: Path, p_value: float | None = None, sim_config: str = "{}", short_actions: bool = False) -> Path:
    records = _records(range(2))
    rows = [(r.states[i], r.actions[i], r.states[i + 1], r.index) for r in records for i in range(3)]
    u_t = np.array([r[1] for r in rows])
    if p_value is not None:
        u_t[0, 0] = p_value
    with h5py.File(path, "w") as f:
        f.attrs.update({"format": "pushdata", "schema_version": "0.1.0", "shape": json.dumps(SHAPE.to_dict()),
                        "seed": 0, "sim_config": sim_config})
        group = f.create_group("transitions")
        group["x_t"], group["x_t1"] = np.array([r[0] for r in rows]), np.array([r[2] for r in rows])
        group["u_t"] = u_t[:2] if short_actions else u_t
        group["trajectory"] = np.array([r[3] for r in rows])
    return path


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"p_value": 480.0}, "would be invalid .*p must lie in"),
    ({"sim_config": '{"time_step": "fast"}'}, "sim_config attribute is not a simulator configuration"),
    ({"sim_config": "[]"}, "sim_config attribute is not a simulator configuration"),
    ({"short_actions": True}, "could not be converted"),
])
def test_upgrade_refuses_what_it_cannot_convert(tmp_path: Path, kwargs: dict[str, Any], message: str) -> None:
    old = _v0(tmp_path / "old.h5", **kwargs)
    with pytest.raises(DatasetError, match=message):
        upgrade_file(old, tmp_path / "new.h5")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.h5"]


def test_upgrade_of_a_good_file_validates(tmp_path: Path) -> None:
    new = upgrade_file(_v0(tmp_path / "old.h5"), tmp_path / "new.h5")
    assert validate_file(new) == []


def test_an_absurd_n_perimeter_inside_a_dataset_is_refused_before_any_table_is_built(tmp_path: Path) -> None:
    path = write_dataset(tmp_path / "d.h5", SHAPE, _records(range(2)), seed=0, sim_config={}, collect_config={})
    with h5py.File(path, "a") as f:
        f.attrs["shape"] = json.dumps(dict(json.loads(f.attrs["shape"]), n_perimeter=10**9))
    with pytest.raises(DatasetError, match="n_perimeter=1000000000 is outside \\[4, 1024\\]"):
        load(path)
