"""The shape-general ``pointnet`` model: invariances, the augmentations' geometry, multi-shape training."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from pushdata import ConfigError, get_shape, load
from pushdata.shapes.generate import random_shapes
from pushmodels import load_checkpoint
from pushmodels.binding import bind_to_shape, family_warning
from pushmodels.errors import CheckpointError
from pushmodels.planar import mean_point_distance, relative_pose
from pushmodels.pointnet import (
    N_VECTOR_COLUMNS,
    PointNetDynamics,
    mirror_push,
    mirror_rows,
    push_features,
    rotate_pairs,
    shape_tables,
    static_rows,
    view_frames,
)
from pushmodels.shape_general import (
    ShapeGeneralConfig,
    evaluate_shape_set,
    finetune,
    load_shape_set,
    save_shape_general,
    train_shape_general,
)


def _model(shape_name: str = "L") -> PointNetDynamics:
    torch.manual_seed(0)
    return PointNetDynamics(get_shape(shape_name), hidden=(32, 32), encoder=(16, 32), embed_dim=16).eval()


def test_prediction_is_a_body_frame_displacement_composed_on_any_pose() -> None:
    model = _model()
    action = torch.tensor([[3.0, 0.2, 0.05], [17.0, -0.4, 0.02]])
    delta = model.displacement(action)
    for pose in ([0.5, 0.0, 0.0], [0.4, -0.2, 2.5], [0.7, 0.3, -1.0]):
        state = torch.tensor([pose, pose], dtype=torch.float32)
        nxt = model(state, action)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        turned = torch.stack([c * delta[:, 0] - s * delta[:, 1], s * delta[:, 0] + c * delta[:, 1]], 1)
        expected_xy = state[:, :2] + turned
        assert torch.allclose(nxt[:, :2], expected_xy, atol=1e-6)


def test_the_shape_embedding_ignores_the_order_of_outline_points() -> None:
    model = _model()
    outline = model.outline[None]
    shuffled = outline[:, torch.randperm(outline.shape[1])]
    a = model.encoder(outline, model.global_features[None])
    b = model.encoder(shuffled, model.global_features[None])
    assert torch.allclose(a, b, atol=1e-6)


def test_binding_to_another_shape_keeps_the_weights_and_changes_the_tables() -> None:
    model = _model("L")
    bound = model.for_shape(get_shape("M"))
    assert bound.shape.name == "M" and bound.n_points == get_shape("M").n_perimeter
    for name, value in model.encoder.state_dict().items():
        assert torch.equal(value, bound.encoder.state_dict()[name])
    assert not torch.equal(model.embedding(), bound.embedding())  # a different shape, a different embedding


def test_rotation_augmentation_matches_a_rotated_shape() -> None:
    polygon = get_shape("L").polygon_body
    arcs = np.array([0.013, 0.1, 0.27, 0.4])
    angle = 0.7
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    rows = torch.tensor(static_rows(polygon, arcs))
    rotated = torch.tensor(static_rows(polygon @ rotation.T, arcs))
    n = len(arcs)
    turned = rotate_pairs(rows, torch.full((n,), angle, dtype=torch.float64), N_VECTOR_COLUMNS // 2)
    assert torch.allclose(turned, rotated, atol=1e-9)


def test_mirror_augmentation_matches_a_mirrored_shape_and_push() -> None:
    polygon = get_shape("M").polygon_body
    perimeter = float(np.linalg.norm(np.roll(polygon, -1, 0) - polygon, axis=1).sum())
    # mirrored about x and listed backwards (still clockwise), starting at the mirror of vertex 0
    mirrored = np.concatenate([polygon[:1], polygon[:0:-1]]) * np.array([1.0, -1.0])
    arcs = np.array([0.021, 0.13, 0.3, 0.52])
    rows = torch.tensor(static_rows(polygon, arcs))
    rows_mirrored = torch.tensor(static_rows(mirrored, perimeter - arcs))
    assert torch.allclose(mirror_rows(rows), rows_mirrored, atol=1e-9)
    action = torch.tensor([[0.0, 0.3, 0.04], [0.0, -0.9, 0.08], [0.0, 1.2, 0.01], [0.0, 0.0, 0.05]],
                          dtype=torch.float64)
    action_mirrored = action * torch.tensor([1.0, -1.0, 1.0], dtype=torch.float64)
    assert torch.allclose(mirror_push(push_features(rows, action)), push_features(rows_mirrored, action_mirrored),
                          atol=1e-12)


def test_views_are_turned_and_mirrored_frames_and_bad_counts_are_refused() -> None:
    assert view_frames(1) == [(0.0, False)]
    assert view_frames(4) == [(0.0, False), (0.0, True), (math.pi, False), (math.pi, True)]
    for views in (0, 3, 18, True):
        with pytest.raises(ConfigError, match="views"):
            PointNetDynamics(get_shape("U"), hidden=(8,), encoder=(8,), embed_dim=4, views=views)
    with pytest.raises(ConfigError, match="views"):
        ShapeGeneralConfig(views=5)


def test_a_frame_averaged_model_plans_with_what_its_evaluation_scores(small_dataset_path: Path) -> None:
    single = _model("U")
    averaged = single.for_shape(get_shape("U"))
    averaged.views = 4
    transitions = load(small_dataset_path).transitions()
    state, action = torch.from_numpy(transitions.state), torch.from_numpy(transitions.action)
    truth = relative_pose(state, torch.from_numpy(transitions.next_state)).float()
    cloud = single.cloud_body[None].expand(len(state), -1, -1)
    data = load_shape_set([small_dataset_path])
    for model in (single, averaged):
        with torch.no_grad():
            through_the_planner = relative_pose(state.float(), model(state.float(), action.float()))
        error = mean_point_distance(cloud, through_the_planner, truth).mean().item() * 1e3
        assert evaluate_shape_set(model, data)["U"]["mean_mm"] == pytest.approx(error, rel=1e-4)
    with torch.no_grad():
        assert not torch.allclose(single.displacement(action.float()), averaged.displacement(action.float()))
    fresh = averaged.for_shape(get_shape("U")).eval()
    with torch.inference_mode():  # the per-view tables cached here serve calls outside inference mode too
        planned = fresh.displacement(action.float())
    with torch.no_grad():
        assert torch.equal(fresh.displacement(action.float()), planned)
    assert averaged.config()["views"] == 4 and "views" not in single.config()  # older configs stay as they were
    assert averaged.for_shape(get_shape("L")).views == 4


def test_the_family_record_counts_generated_families_and_user_shapes_as_other() -> None:
    from pushmodels.shape_general import _family_record

    shapes = [*random_shapes(3, seed=2, families=["notched", "star"]), get_shape("U")]
    named = type(shapes[0])("my-shape-s", shapes[0].polygon_body)  # a user's name with "-s" in it: no family
    assert _family_record([*shapes, named])["families"] == {"notched": 2, "star": 1, "other": 2}


def test_shape_tables_agree_with_the_perimeter_table() -> None:
    shape = get_shape("U")
    tables = shape_tables(shape)
    assert np.allclose(tables["static"][:, :2], shape.perimeter_points_body, atol=1e-12)
    assert np.allclose(tables["static"][:, 2:4], shape.perimeter_normals_body, atol=1e-12)
    assert tables["outline"].shape == (64 + shape.n_cloud, 5)


def test_a_per_shape_checkpoint_is_not_bound_to_another_shape() -> None:
    from pushmodels import resolve_checkpoint

    with pytest.raises(CheckpointError, match="pointnet-any"):
        bind_to_shape(resolve_checkpoint("deep-U"), get_shape("L"))


@pytest.fixture(scope="module")
def family_paths(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Real simulated datasets of four generated shapes (6 trajectories x 5 pushes each)."""
    from pushdata.collect.build import build_dataset
    from pushdata.collect.trajectory import CollectConfig

    folder = tmp_path_factory.mktemp("family")
    config = CollectConfig(trajectories=6, steps=5, seed=0, workers=1)
    return [build_dataset(shape, folder / f"{shape.name}.h5", config) for shape in random_shapes(4, seed=5)]


@pytest.mark.slow
def test_multi_shape_training_learns_saves_loads_and_fine_tunes(family_paths: list[Path], tmp_path: Path,
                                                                 small_dataset_path: Path) -> None:
    data = load_shape_set([family_paths[0].parent])
    assert len(data.shapes) == 4 and len(np.unique(data.shape_index)) == 4
    config = ShapeGeneralConfig(epochs=60, shapes_per_batch=3, pushes_per_shape=32, validation_shapes=0.25,
                                model={"hidden": [64, 64], "encoder": [16, 32], "embed_dim": 16})
    model, history, split = train_shape_general(data, config)
    assert len(split["validation_shapes"]) == 1 and len(split["train_shapes"]) == 3
    assert history[-1].train_loss < 0.75 * history[0].train_loss
    again, history_again, _ = train_shape_general(data, config)  # the same seed, the same model
    assert [r.val_loss for r in history_again] == [r.val_loss for r in history]

    folder = save_shape_general(model, tmp_path / "pointnet-test", data=data, config=config, history=history,
                                split=split)
    loaded = load_checkpoint(folder)
    for name, value in model.state_dict().items():
        assert torch.equal(value, loaded.model.state_dict()[name])
    assert loaded.meta["shape_general"]["families"] == {"convex": 1, "star": 1, "letter": 1, "cam": 1}
    assert "(`shapes/family`: 1 cam, 1 convex, 1 letter, 1 star;" in (folder / "README.md").read_text()
    bound = bind_to_shape(loaded, get_shape("U"))
    assert bound.shape.name == "U"
    zero_shot = evaluate_shape_set(bound.model, load_shape_set([small_dataset_path]))["U"]["mean_mm"]
    assert np.isfinite(zero_shot)

    tuned, tune_history, _, tune_data = finetune(
        bound.model, small_dataset_path, ShapeGeneralConfig(epochs=15, learning_rate=5e-4, shapes_per_batch=1,
                                                            pushes_per_shape=32, validation_shapes=0.0))
    assert tuned.shape.name == "U" and min(r.val_loss for r in tune_history) < tune_history[0].val_loss * 1.5
    assert evaluate_shape_set(tuned, tune_data)["U"]["mean_mm"] < zero_shot


def test_a_shape_far_outside_the_family_gets_a_warning() -> None:
    meta = {"shape_general": {"size_range_m": [0.08, 0.22], "aspect_range": [1.0, 5.0],
                              "area_range_m2": [0.002, 0.03]}}
    assert family_warning(meta, get_shape("U")) is None
    from pushdata import Shape

    long_bar = Shape("long_bar", np.array([[0, 0], [0.45, 0], [0.45, 0.03], [0, 0.03]]))
    assert "outside" in (family_warning(meta, long_bar) or "")
