"""The SE(2)-invariant ``geo`` model: registered, invariant, body-frame features, real training, the zoo."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

import pushmodels
from pushdata import ConfigError, get_shape
from pushmodels import TrainConfig, train
from pushmodels.geo import GEO_FEATURES, GeoMLP
from pushmodels.planar import compose, relative_pose

ROOT = Path(__file__).resolve().parents[2]
SHAPES = ("U", "L", "M")


def _actions(n: int, n_points: int, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.stack([torch.randint(0, n_points, (n,), generator=g).float(),
                        (torch.rand(n, generator=g) * 2 - 1) * math.pi / 2, torch.rand(n, generator=g) * 0.1], 1)


def _poses(n: int, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.stack([torch.rand(n, generator=g) * 2 - 1, torch.rand(n, generator=g) * 2 - 1,
                        (torch.rand(n, generator=g) * 2 - 1) * math.pi], 1)


@pytest.fixture(scope="module")
def geo_u() -> GeoMLP:
    model = pushmodels.load_pretrained("geo-U")
    assert isinstance(model, GeoMLP)
    return model


def test_geo_is_registered_and_declares_invariance() -> None:
    assert "geo" in pushmodels.list_models()
    model = pushmodels.create("geo", "U")
    assert isinstance(model, GeoMLP) and model.model_name == "geo" and model.invariant is True
    assert pushmodels.get_model_entry("geo").default_schedule == "onecycle"
    assert TrainConfig(model="geo").resolved_schedule() == "onecycle"
    for name in ("baseline", "deep"):
        paper = pushmodels.create(name, "U")
        assert paper.invariant is False and TrainConfig(model=name).resolved_schedule() == "plateau"
        with pytest.raises(ConfigError, match="not SE\\(2\\)-invariant"):
            paper.displacement(_actions(4, 48, 0))
    assert model.feature_names() == list(GEO_FEATURES)


def test_bad_options_are_config_errors() -> None:
    for options, match in (({"hidden": []}, "hidden"), ({"hidden": [0]}, "hidden width"),
                           ({"neighbours": -1}, "neighbours"), ({"activation": "swish"}, "activation"),
                           ({"length_scaled": 1}, "length_scaled"), ({"point_embedding": 1.5}, "point_embedding")):
        with pytest.raises(ConfigError, match=match):
            pushmodels.create("geo", "U", **options)


def test_push_features_are_the_body_frame_geometry_of_the_action() -> None:
    shape = get_shape("L")
    model = pushmodels.create("geo", shape)
    assert isinstance(model, GeoMLP)
    model = model.double()
    action = _actions(64, shape.n_perimeter, 1).double()
    features, p = model.push_features(action)
    names = list(model.feature_names()[model.n_static:])
    column = {name: features[:, i].numpy() for i, name in enumerate(names)}
    points, normals = shape.perimeter_points_body[p.numpy()], shape.perimeter_normals_body[p.numpy()]
    phi_b = action[:, 1].numpy() + np.arctan2(normals[:, 1], normals[:, 0])  # the simulator's phi_B = phi + psi
    direction = -np.stack([np.cos(phi_b), np.sin(phi_b)], 1)
    np.testing.assert_allclose(np.stack([column["d_x"], column["d_y"]], 1), direction, atol=1e-6)
    np.testing.assert_allclose(column["c_cross_d"], points[:, 0] * direction[:, 1] - points[:, 1] * direction[:, 0],
                               atol=1e-6)
    np.testing.assert_allclose(column["l"], action[:, 2].numpy())
    table = model.static_table.double().numpy()
    np.testing.assert_allclose(table[:, :2], shape.perimeter_points_body, atol=1e-6)
    np.testing.assert_allclose(table[:, 4:6], np.roll(shape.perimeter_points_body, 1, 0) - shape.perimeter_points_body,
                               atol=1e-6)


@pytest.mark.parametrize("name", SHAPES)
def test_the_same_action_from_any_world_pose_gives_the_same_body_frame_displacement(name: str) -> None:
    model = pushmodels.load_pretrained(f"geo-{name}")
    actions = _actions(16, model.n_points, 2)
    with torch.inference_mode():
        reference = model.displacement(actions)
        for seed in range(8):
            states = _poses(16, seed).double()
            delta = relative_pose(states, model(states, actions.double()))
            torch.testing.assert_close(delta.float(), reference, atol=1e-6, rtol=1e-5)
            torch.testing.assert_close(model(states, actions.double()), compose(states, reference.double()),
                                       atol=1e-7, rtol=0)


def test_a_push_of_length_zero_moves_nothing(geo_u: GeoMLP) -> None:
    actions = _actions(32, geo_u.n_points, 3)
    actions[:, 2] = 0.0
    with torch.inference_mode():
        assert torch.equal(geo_u.displacement(actions), torch.zeros(32, 3))


def test_short_real_training_beats_the_paper_models_on_held_out_pushes(tmp_path: Path) -> None:
    """60 epochs on the shipped U data (2000 real pushes): already better than the zoo's deep-U (3.3 mm)."""
    config = TrainConfig(model="geo", model_config={"hidden": [64, 64]}, epochs=60, lr=3e-3, seed=0)
    result = train(config, ROOT / "datasets" / "U.h5", tmp_path / "geo-U")
    assert result.metrics["best_val_loss_m"] < 3.0e-3
    assert result.history[-1].lr < 1e-4  # the one-cycle schedule annealed the learning rate
    test = pushmodels.evaluate(result.out_dir, ROOT / "datasets" / "test" / "U-test.h5")
    assert test.split == "all" and test.n_transitions == 500
    assert test.one_step["point_error_mm"]["mean"] < 3.3
    loaded = pushmodels.load_checkpoint(result.out_dir)
    assert loaded.meta["train"]["schedule"] == "onecycle" and loaded.meta["model"]["config"]["hidden"] == [64, 64]
    actions = _actions(8, 48, 4)
    torch.testing.assert_close(loaded.model.displacement(actions), result.model.displacement(actions))


def test_training_is_deterministic_with_a_seed(small_dataset_path: Path, tmp_path: Path) -> None:
    config = TrainConfig(model="geo", model_config={"hidden": [32, 32]}, epochs=5, seed=4)
    first = train(config, small_dataset_path, tmp_path / "a")
    second = train(config, small_dataset_path, tmp_path / "b")
    assert (first.out_dir / "model.safetensors").read_bytes() == (second.out_dir / "model.safetensors").read_bytes()


@pytest.mark.parametrize("name", SHAPES)
def test_zoo_geo_models_meet_the_target_on_the_held_out_test_sets(name: str) -> None:
    """The shipped geo models on the separately seeded test builds (nothing was selected on them)."""
    report = pushmodels.evaluate(pushmodels.resolve_checkpoint(f"geo-{name}"),
                                 ROOT / "datasets" / "test" / f"{name}-test.h5")
    assert report.split == "all" and report.n_trajectories == 50
    assert report.one_step["point_error_mm"]["mean"] <= 1.5
