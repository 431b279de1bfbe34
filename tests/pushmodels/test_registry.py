"""The registry lists and builds every model; each model honours the DynamicsModel contract."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

import pushmodels
from pushdata.errors import ConfigError
from pushdata.shapes import get_shape
from pushmodels.features import paper_input


@pytest.fixture(scope="module")
def shape_u():
    return get_shape("U")


def _batch(n: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    state = torch.stack([torch.rand(n, generator=g) * 0.4 + 0.3, torch.rand(n, generator=g) * 0.4 - 0.2,
                         (torch.rand(n, generator=g) * 2 - 1) * math.pi], 1)
    action = torch.stack([torch.randint(0, 48, (n,), generator=g).float(), torch.rand(n, generator=g) - 0.5,
                          torch.rand(n, generator=g) * 0.05 + 0.01], 1)
    return state, action


def test_list_models_and_pattern() -> None:
    assert {"baseline", "deep", "geo"} <= set(pushmodels.list_models())
    assert pushmodels.list_models("d*") == ["deep"]
    assert pushmodels.list_models("*line") == ["baseline"]
    assert pushmodels.list_models("nothing*") == []


def test_describe_models() -> None:
    records = {r["name"]: r for r in pushmodels.describe_models()}
    assert {"baseline", "deep", "geo"} <= set(records)
    assert records["baseline"]["n_parameters"] == 56 * 200 + 200 + 200 * 200 + 200 + 200 * 3 + 3
    assert records["deep"]["default_epochs"] == 200 and records["baseline"]["default_epochs"] == 100
    assert records["deep"]["summary"].startswith("The paper's deeper")


def test_unknown_model_suggests_close_names(shape_u) -> None:
    with pytest.raises(ConfigError, match=r"unknown model 'depp'.*Did you mean 'deep'"):
        pushmodels.create("depp", shape_u)


def test_duplicate_registration_is_an_error() -> None:
    with pytest.raises(ConfigError, match="already registered"):
        pushmodels.register_model("deep")(pushmodels.mlp.DeepMLP)


def test_bad_architecture_option_is_a_config_error(shape_u) -> None:
    with pytest.raises(ConfigError, match="bad options"):
        pushmodels.create("baseline", shape_u, widht=3)
    with pytest.raises(ConfigError, match="dropout"):
        pushmodels.create("deep", shape_u, dropout=1.5)


def test_architectures_follow_the_paper(shape_u) -> None:
    baseline = pushmodels.create("baseline", shape_u)
    n_in = 48 + 8
    assert baseline.input_layer.weight.shape == (200, n_in)
    assert baseline.hidden_layer.weight.shape == (200, 200)
    assert baseline.output_layer.weight.shape == (3, 200)
    deep = pushmodels.create("deep", shape_u)
    widths = [deep.input_layer.out_features] + [layer.out_features for layer in deep.linears]
    assert widths == [256, 128, 64]
    assert [n.num_features for n in deep.norms] == [256, 128, 64]
    assert deep.drop.p == pytest.approx(0.1)


@pytest.mark.parametrize("name", pushmodels.list_models())
def test_every_model_predicts_batched_next_states(name: str, shape_u) -> None:
    model = pushmodels.create(name, shape_u)
    assert not model.training and model.model_name == name
    state, action = _batch(257)
    with torch.inference_mode():
        out = model(state, action)
    assert out.shape == (257, 3) and out.dtype == torch.float32 and torch.isfinite(out).all()
    assert (out[:, 2] > -math.pi).all() and (out[:, 2] <= math.pi).all()
    # the body-frame residual: identity output normalisation + zero network output is "no motion"
    assert torch.allclose(model.predict_delta(state, action), model.network(*model.features(state, action)))


@pytest.mark.parametrize("name", ["baseline", "deep"])  # the paper-layout models (geo reads no such row)
def test_first_layer_equals_the_dense_layer_on_the_paper_input(name: str, shape_u) -> None:
    model = pushmodels.create(name, shape_u)
    model.input_mean.fill_(0.0)
    model.input_std.fill_(1.0)
    state, action = _batch(64, seed=3)
    dense = torch.nn.functional.linear(paper_input(state, action, model.perimeter_points_body),
                                       model.input_layer.weight, model.input_layer.bias)
    features, p = model.features(state, action)
    assert torch.allclose(model.input_layer(features, p), dense, atol=1e-5)


@pytest.mark.parametrize("name", pushmodels.list_models())
def test_point_index_as_float_or_separate_long_gives_the_same_prediction(name: str, shape_u) -> None:
    model = pushmodels.create(name, shape_u)
    state, action = _batch(32, seed=5)
    as_double = action.double()
    nearly = action.clone()
    nearly[:, 0] += 1e-4  # MPPI-style float index that rounds to the same point
    with torch.inference_mode():
        reference = model(state, action)
        assert torch.equal(model(state, nearly), reference)
        assert torch.allclose(model(state.double(), as_double).float(), reference)
        scrambled = action.clone()
        scrambled[:, 0] = 0.0
        assert torch.equal(model(state, scrambled, point_index=action[:, 0].long()), reference)


@pytest.mark.parametrize("name", pushmodels.list_models())
def test_prediction_is_invariant_to_theta_wrap(name: str, shape_u) -> None:
    model = pushmodels.create(name, shape_u)
    state, action = _batch(16, seed=2)
    shifted = state.clone()
    shifted[:, 2] += 2 * math.pi
    with torch.inference_mode():
        assert torch.allclose(model(state, action), model(shifted, action), atol=1e-5)


@pytest.mark.parametrize("name", pushmodels.list_models())
def test_predict_accepts_numpy_and_single_rows(name: str, shape_u) -> None:
    model = pushmodels.create(name, shape_u)
    state, action = _batch(10)
    batch = model.predict(state.numpy(), action.numpy())
    assert isinstance(batch, np.ndarray) and batch.shape == (10, 3) and batch.dtype == np.float64
    single = model.predict(state[3].tolist(), action[3].tolist())
    assert single.shape == (3,)
    np.testing.assert_allclose(single, batch[3], atol=1e-6)
    tensor = model.predict(state, action, batch_size=3)
    assert isinstance(tensor, torch.Tensor)
    np.testing.assert_allclose(tensor.double().numpy(), batch, atol=1e-6)
    with pytest.raises(ConfigError, match="one action per state"):
        model.predict(state[:4], action[:3])


def test_output_dtype_follows_the_state(shape_u) -> None:
    model = pushmodels.create("deep", shape_u)
    state, action = _batch(8)
    with torch.inference_mode():
        single = model(state, action)
        double = model(state.double(), action.double())
        assert single.dtype == torch.float32 and double.dtype == torch.float64
        torch.testing.assert_close(double.float(), single)
        assert model.double()(state, action).dtype == torch.float32
