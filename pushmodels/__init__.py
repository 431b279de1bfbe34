"""pushmodels: learned pushing dynamics ``x_t+1 = f(x_t, u_t)`` for one shape, and their checkpoints.

Quick tour::

    import pushmodels
    pushmodels.list_models()                      # ['baseline', 'deep']
    model = pushmodels.create("deep", "U")        # a DynamicsModel (torch.nn.Module), eval mode
    next_state = model(state, action)             # (B, 3) world [x, y, theta] from (B, 3), (B, 3)
    result = pushmodels.train(pushmodels.TrainConfig(model="deep"), "datasets/U.h5", "out/deep-U")
    report = pushmodels.evaluate("out/deep-U")    # errors on its held-out trajectories
    model = pushmodels.load_pretrained("deep-U")  # from the package zoo

See :mod:`pushmodels.base` for the output mapping, :mod:`pushmodels.features` for the input layout,
:mod:`pushmodels.loss` for the loss and :mod:`pushmodels.checkpoint` for the file format.
"""

from pushmodels import geo as _geo  # noqa: F401  (registers "geo")
from pushmodels import mlp as _mlp  # noqa: F401  (registers "baseline" and "deep")
from pushmodels import pointnet as _pointnet  # noqa: F401  (registers "pointnet")
from pushmodels._factory import create, describe_models
from pushmodels._registry import get_model_entry, is_model, list_models, register_model
from pushmodels.base import DynamicsModel
from pushmodels.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from pushmodels.config import TrainConfig
from pushmodels.errors import CheckpointError
from pushmodels.evaluate import Comparison, EvalReport, compare, evaluate
from pushmodels.features import check_actions
from pushmodels.loss import point_errors, pose_loss
from pushmodels.pretrained import list_pretrained, load_pretrained, pretrained_path, resolve_checkpoint
from pushmodels.train import EpochStats, TrainResult, fit, train

__all__ = [
    "Checkpoint",
    "CheckpointError",
    "Comparison",
    "DynamicsModel",
    "EpochStats",
    "EvalReport",
    "TrainConfig",
    "TrainResult",
    "check_actions",
    "compare",
    "create",
    "describe_models",
    "evaluate",
    "fit",
    "get_model_entry",
    "is_model",
    "list_models",
    "list_pretrained",
    "load_checkpoint",
    "load_pretrained",
    "point_errors",
    "pose_loss",
    "pretrained_path",
    "register_model",
    "resolve_checkpoint",
    "save_checkpoint",
    "train",
]
