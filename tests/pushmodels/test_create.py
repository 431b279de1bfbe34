"""``pushmodels.create(name, shape, pretrained=...)``, in the style of timm's ``create_model``."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import pushmodels
from pushdata import Shape, get_shape
from pushdata.errors import ConfigError
from pushmodels import CheckpointError


@pytest.mark.parametrize("name", ["baseline", "deep"])
@pytest.mark.parametrize("shape", ["U", "L", "M"])
def test_pretrained_is_the_zoo_model(name: str, shape: str) -> None:
    model = pushmodels.create(name, shape, pretrained=True)
    zoo = pushmodels.load_pretrained(f"{name}-{shape}")
    assert not model.training and model.model_name == name and model.shape.name == shape
    state = torch.tensor([[0.55, 0.0, 0.3]] * 2, dtype=torch.float32)
    action = torch.tensor([[3.0, 0.1, 0.05], [10.0, -0.4, 0.08]], dtype=torch.float32)
    torch.testing.assert_close(model(state, action), zoo(state, action), rtol=0, atol=0)


@pytest.mark.parametrize("name", pushmodels.list_models())
def test_untrained_model_for_a_shape(name: str) -> None:
    fresh = pushmodels.create(name, "L")
    assert not fresh.training and fresh.shape.name == "L"
    assert fresh.normalization()["input_mean"] == pytest.approx([0.0] * len(fresh.normalization()["input_mean"]))


def test_unknown_names_suggest_close_ones() -> None:
    with pytest.raises(ConfigError, match="Did you mean 'deep'"):
        pushmodels.create("depp", "U", pretrained=True)
    with pytest.raises(ConfigError, match="Did you mean 'baseline'"):
        pushmodels.create("baselin", "U")


def test_pretrained_refusals_say_what_to_do() -> None:
    with pytest.raises(ConfigError, match="drop the options"):
        pushmodels.create("deep", "U", pretrained=True, hidden=[8])
    other = Shape("box", np.array([[0, 0], [0.1, 0], [0.1, 0.08], [0, 0.08]], dtype=float))
    with pytest.raises(CheckpointError, match="no pretrained 'deep' model for shape 'box'.*deep-L, deep-M, deep-U"):
        pushmodels.create("deep", other, pretrained=True)
    coarse = get_shape("U", n_perimeter=24)  # same name, another perimeter table: the indices p would differ
    with pytest.raises(CheckpointError, match="another geometry or perimeter table"):
        pushmodels.create("deep", coarse, pretrained=True)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_pretrained_shape_general_model_is_bound_to_the_shape() -> None:
    from pushmodels.binding import bind_to_shape

    if "pointnet-any" not in {r["name"] for r in pushmodels.list_pretrained()}:
        pytest.skip("no shape-general model in the zoo")
    model = pushmodels.create("pointnet", "L", pretrained=True)
    bound = bind_to_shape(pushmodels.resolve_checkpoint("pointnet-any"), get_shape("L")).model
    assert model.shape.name == "L" and not model.training
    state = torch.tensor([[0.5, 0.1, -0.4]], dtype=torch.float32)
    action = torch.tensor([[5.0, 0.2, 0.06]], dtype=torch.float32)
    torch.testing.assert_close(model(state, action), bound(state, action), rtol=0, atol=0)
