"""Schema 1.1 multi-shape files: one dataset whose trajectories carry their shape."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

import pushdata
from pushctl.main import app
from pushdata.collect.build import build_dataset
from pushdata.collect.trajectory import CollectConfig
from pushdata.errors import DatasetError, SchemaVersionError
from pushdata.format import schema as S
from pushdata.format.merge import merge_datasets
from pushdata.planar import clouds_world
from pushdata.shapes.generate import random_shapes


@pytest.fixture(scope="module")
def two_shapes(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    folder = tmp_path_factory.mktemp("two")
    config = CollectConfig(trajectories=3, steps=3, seed=0, workers=1)
    return [build_dataset(s, folder / f"{s.name}.h5", config) for s in random_shapes(2, seed=21)]


def test_merging_shapes_gives_one_valid_file_whose_rows_carry_their_shape(two_shapes: list[Path],
                                                                           tmp_path: Path) -> None:
    singles = [pushdata.load(p) for p in two_shapes]
    assert all(ds.schema_version == S.SCHEMA_VERSION and not ds.multi_shape for ds in singles)
    out = merge_datasets(two_shapes, tmp_path / "both.h5", multi_shape=True)
    ds = pushdata.load(out)  # validates: per-shape push points, reachability and clouds
    assert ds.schema_version == S.SCHEMA_VERSION and ds.multi_shape
    assert [s.name for s in ds.shapes] == [s.shape.name for s in singles]
    t = ds.transitions(clouds=True)
    assert np.bincount(t.shape_index).tolist() == [len(s.transitions()) for s in singles]
    for k, single in enumerate(singles):
        rows = t.shape_index == k
        assert np.array_equal(t.state[rows], single.transitions().state)
        assert np.allclose(t.cloud[rows], clouds_world(single.shape.cloud_body, t.state[rows]), atol=1e-6)
    frame = ds.to_pandas()
    assert list(frame["shape"].unique()) == [s.shape.name for s in singles]
    with h5py.File(out) as f:  # readable without pushctl: a group per shape and a shape number per trajectory
        assert sorted(f[S.SHAPES_GROUP]) == ["0000", "0001"]
        assert f[S.TRAJ_GROUP][S.TRAJ_SHAPE][()].tolist() == [0, 0, 0, 1, 1, 1]


def test_different_shapes_need_the_flag_and_the_same_file_twice_is_refused(two_shapes: list[Path],
                                                                            tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="--multi-shape"):
        merge_datasets(two_shapes, tmp_path / "x.h5")
    with pytest.raises(DatasetError, match="again"):
        merge_datasets([two_shapes[0], two_shapes[0]], tmp_path / "y.h5", multi_shape=True)
    assert not (tmp_path / "x.h5").exists() and not (tmp_path / "y.h5").exists()


def test_a_per_shape_model_refuses_a_multi_shape_file_and_the_stream_mixes_shapes(two_shapes: list[Path],
                                                                                  tmp_path: Path) -> None:
    import pushmodels
    from pushmodels.stream import TransitionStream

    out = merge_datasets(two_shapes, tmp_path / "both.h5", multi_shape=True)
    with pytest.raises(DatasetError, match="holds 2 shapes"):
        pushmodels.train(pushmodels.TrainConfig(model="deep", epochs=1), out, tmp_path / "ck")
    assert not (tmp_path / "ck").exists()
    batch = next(iter(TransitionStream(out, batch_size=64, shuffle=True, seed=1)))
    assert set(batch["shape_index"].tolist()) == {0, 1}


def test_a_newer_minor_version_is_still_refused(two_shapes: list[Path], tmp_path: Path) -> None:
    path = tmp_path / "newer.h5"
    path.write_bytes(two_shapes[0].read_bytes())
    with h5py.File(path, "a") as f:
        major, minor, _ = S.parse_version(S.SCHEMA_VERSION)
        f.attrs["schema_version"] = f"{major}.{minor + 1}.0"
    with pytest.raises(SchemaVersionError, match="newer"):
        pushdata.load(path)


def test_a_build_over_a_shape_folder_into_one_h5_gives_a_multi_shape_file(tmp_path: Path) -> None:
    runner = CliRunner()
    assert runner.invoke(app, ["shape", "random", "--count", "2", "--seed", "3", "--out",
                               str(tmp_path / "shapes")]).exit_code == 0
    result = runner.invoke(app, ["dataset", "build", "--shape", str(tmp_path / "shapes"), "--trajectories", "2",
                                 "--steps", "2", "--workers", "1", "--out", str(tmp_path / "family.h5")])
    assert result.exit_code == 0, result.output
    ds = pushdata.load(tmp_path / "family.h5")
    assert len(ds.shapes) == 2 and ds.n_trajectories == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["family.h5", "shapes"]  # the parts are gone
